#pragma once
// Zero-fill incomplete Cholesky factor A ~ L L^T (Meijerink & van der Vorst 1977), kept on the pattern
// of A's lower triangle, in the matrix's own order. The pressure matrix is a symmetric M-matrix, for
// which IC(0) exists without shifts. Implements the preconditioner interface of Eigen's
// ConjugateGradient (compute / solve / info).

#include <Eigen/SparseCore>
#include <cmath>
#include <vector>

namespace mpscave::sim {

class IncompleteCholesky0 {
 public:
  IncompleteCholesky0() = default;
  template <class Matrix>
  explicit IncompleteCholesky0(const Matrix& a) {
    compute(a);
  }

  template <class Matrix>
  IncompleteCholesky0& analyzePattern(const Matrix&) {
    return *this;
  }
  template <class Matrix>
  IncompleteCholesky0& factorize(const Matrix& a) {
    return compute(a);
  }

  /// `a`: compressed row-major symmetric matrix holding both triangles, sorted column indices.
  template <class Matrix>
  IncompleteCholesky0& compute(const Matrix& a) {
    const int n = static_cast<int>(a.rows());
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    const double* value = a.valuePtr();
    // Pattern of L: the lower triangle of A, row by row (diagonal last in each row).
    rowStart_.assign(n + 1, 0);
    for (int i = 0; i < n; ++i) {
      int count = 0;
      for (int p = outer[i]; p < outer[i + 1]; ++p) count += inner[p] <= i;
      rowStart_[i + 1] = rowStart_[i] + count;
    }
    col_.resize(rowStart_[n]);
    val_.resize(rowStart_[n]);
    diag_.resize(n);
    for (int i = 0; i < n; ++i) {
      int q = rowStart_[i];
      for (int p = outer[i]; p < outer[i + 1]; ++p)
        if (inner[p] <= i) {
          col_[q] = inner[p];
          val_[q++] = value[p];
        }
    }
    // Row-oriented factorisation with a dense scatter of the current row.
    std::vector<double> row(n, 0.0);
    for (int i = 0; i < n; ++i) {
      const int b = rowStart_[i], e = rowStart_[i + 1];
      for (int q = b; q < e; ++q) row[col_[q]] = val_[q];
      double d = 0.0;
      for (int q = b; q < e; ++q) {
        const int k = col_[q];
        if (k == i) {
          d = row[i];
          break;
        }
        // L_ik = (A_ik - sum_{j<k} L_ij L_kj) / L_kk, over the pattern of row k.
        double s = row[k];
        for (int r = rowStart_[k]; r < rowStart_[k + 1] - 1; ++r) s -= row[col_[r]] * val_[r];
        s /= diag_[k];
        row[k] = s;
      }
      for (int q = b; q < e && col_[q] < i; ++q) d -= row[col_[q]] * row[col_[q]];
      if (!(d > 0.0))
        d = std::abs(row[i]) > 0.0 ? std::abs(row[i]) : 1.0;  // not for an M-matrix; stay usable
      diag_[i] = std::sqrt(d);
      for (int q = b; q < e; ++q) {
        val_[q] = col_[q] == i ? diag_[i] : row[col_[q]];
        row[col_[q]] = 0.0;
      }
    }
    return *this;
  }

  /// z = (L L^T)^{-1} r.
  template <class Rhs>
  Eigen::VectorXd solve(const Rhs& r) const {
    const int n = static_cast<int>(diag_.size());
    Eigen::VectorXd z = r;
    for (int i = 0; i < n; ++i) {  // L y = r
      double s = z[i];
      for (int q = rowStart_[i]; q < rowStart_[i + 1] - 1; ++q) s -= val_[q] * z[col_[q]];
      z[i] = s / diag_[i];
    }
    for (int i = n - 1; i >= 0; --i) {  // L^T z = y
      z[i] /= diag_[i];
      const double zi = z[i];
      for (int q = rowStart_[i]; q < rowStart_[i + 1] - 1; ++q) z[col_[q]] -= val_[q] * zi;
    }
    return z;
  }

  Eigen::ComputationInfo info() const { return Eigen::Success; }

 private:
  std::vector<int> rowStart_;
  std::vector<int> col_;
  std::vector<double> val_;
  std::vector<double> diag_;
};

}  // namespace mpscave::sim
