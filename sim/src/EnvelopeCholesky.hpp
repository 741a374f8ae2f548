#pragma once
// Cholesky factor E = L L^T of a small symmetric positive definite matrix in its own order, stored by
// envelope (Jennings 1966; George & Liu 1981, ch. 4): row i of L holds columns first_i .. i, first_i
// being the first column of row i of E, and all fill stays inside that envelope. For the deflation's
// coarse matrix (AggregateDeflation.hpp) the order is the aggregates', which follows the rows' cell
// order, slab by slab across the domain's long side: the envelope is a band a few aggregate layers
// wide. Dense rows of L factor and solve faster than a general sparse factor, which besides spends time
// on an ordering and a symbolic analysis at every step. Measured on coarse matrices of the benchmark's
// dam breaks (one thread), factor / solve:
//   2D, 344 aggregates:  65 / 6.7 us here; Eigen's SimplicialLLT 141 / 10 us (AMD order), 111 / 12 us
//                        (this order);
//   3D, 614 aggregates:  0.54 ms / 27 us; 1.96 ms / 56 us (AMD), 1.31 ms / 63 us;
//   3D, 1,566:           3.4 ms / 92 us; 11.6 ms / 198 us (AMD), 7.5 ms / 229 us.
// AMD's factor was the smaller (145,500 entries against 185,100 in the 1,566 case), not the faster.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <vector>

namespace mpscave::sim {

class EnvelopeCholesky {
 public:
  /// Row starts of the envelope of the k x k matrix whose lower-triangle entries are `lower` (row >= col).
  /// Returns the estimated multiply-adds of the factorisation, sum over rows of (i - first_i)^2 / 2.
  double analyse(int k, const std::vector<Eigen::Triplet<double>>& lower) {
    k_ = k;
    first_.resize(static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) first_[i] = i;
    for (const auto& t : lower) first_[t.row()] = std::min(first_[t.row()], t.col());
    start_.resize(static_cast<std::size_t>(k) + 1);
    start_[0] = 0;
    double work = 0.0;
    for (int i = 0; i < k; ++i) {
      const int width = i - first_[i];
      start_[i + 1] = start_[i] + width + 1;
      work += 0.5 * width * width;
    }
    return work;
  }

  /// Factors the matrix analyse() saw, with these values. False if it is not positive definite.
  bool factor(const std::vector<Eigen::Triplet<double>>& lower) {
    l_.assign(static_cast<std::size_t>(start_[k_]), 0.0);
    inverseDiagonal_.resize(static_cast<std::size_t>(k_));
    double* l = l_.data();
    for (const auto& t : lower) l[offset(t.row()) + t.col()] += t.value();
    for (int i = 0; i < k_; ++i) {  // L_ij = (E_ij - sum_{t<j} L_it L_jt) / L_jj over the envelopes
      const int oi = offset(i);
      for (int j = first_[i]; j < i; ++j) {
        const int from = std::max(first_[i], first_[j]);
        l[oi + j] =
            (l[oi + j] - dot(l + (oi + from), l + (offset(j) + from), j - from)) * inverseDiagonal_[j];
      }
      const double d = l[oi + i] - dot(l + (oi + first_[i]), l + (oi + first_[i]), i - first_[i]);
      if (!(d > 0.0)) return false;
      l[oi + i] = std::sqrt(d);
      inverseDiagonal_[i] = 1.0 / l[oi + i];
    }
    return true;
  }

  /// g := E^{-1} g.
  void solveInPlace(Eigen::VectorXd& g) const {
    double* x = g.data();
    const double* l = l_.data();
    for (int i = 0; i < k_; ++i)  // L y = g, row by row
      x[i] = (x[i] - dot(l + (offset(i) + first_[i]), x + first_[i], i - first_[i])) * inverseDiagonal_[i];
    for (int i = k_ - 1; i >= 0; --i) {  // L^T x = y, column by column (row i of L is column i of L^T)
      x[i] *= inverseDiagonal_[i];
      const double xi = x[i];
      const int oi = offset(i);
      for (int j = first_[i]; j < i; ++j) x[j] -= l[oi + j] * xi;
    }
  }

 private:
  /// L_ij is l_[offset(i) + j] for first_i <= j <= i (offset(i) itself may be negative: add j first).
  int offset(int i) const { return start_[i] - first_[i]; }

  /// sum a[t] b[t], t < n, in four partial sums (a fixed order: the same bits on every run).
  static double dot(const double* a, const double* b, int n) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int t = 0;
    for (; t + 4 <= n; t += 4) {
      s0 += a[t] * b[t];
      s1 += a[t + 1] * b[t + 1];
      s2 += a[t + 2] * b[t + 2];
      s3 += a[t + 3] * b[t + 3];
    }
    for (; t < n; ++t) s0 += a[t] * b[t];
    return (s0 + s1) + (s2 + s3);
  }

  int k_ = 0;
  std::vector<int> first_, start_;
  std::vector<double> l_, inverseDiagonal_;
};

}  // namespace mpscave::sim
