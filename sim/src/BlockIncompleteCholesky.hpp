#pragma once
// Zero-fill incomplete Cholesky factor A ~ L L^T (Meijerink & van der Vorst 1977) of each diagonal block
// of A (block Jacobi over IC(0)): rows cut into contiguous blocks, entries coupling two blocks dropped, so
// that the blocks factor and apply in parallel. The pressure matrix is a symmetric M-matrix, for which
// IC(0) exists without shifts. Its rows come in cell order, so a block is a slab of the domain and the
// dropped couplings are only those across the slabs' faces (a few more iterations). The factor is
// stored in single precision: it only steers the iteration (the residual is computed with A in double),
// and half the bytes are what a triangular solve spends its time on.

#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <cmath>
#include <vector>

#include "SparseKernels.hpp"

namespace mpscave::sim {

class BlockIncompleteCholesky {
 public:
  /// `a`: compressed row-major symmetric matrix holding both triangles, sorted column indices.
  /// `blocks` >= 1 contiguous blocks of (nearly) equal row count.
  template <class Matrix>
  void compute(const Matrix& a, int blocks) {
    const int n = static_cast<int>(a.rows());
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    const double* value = a.valuePtr();
    splitRows(n, blocks, blockStart_);
    // Pattern of L: the lower triangle of A within the row's block, row by row (diagonal last).
    rowStart_.assign(static_cast<std::size_t>(n) + 1, 0);
    forEachBlock([&](int first, int last) {
      for (int i = first; i < last; ++i) {
        int count = 0;
        for (int p = outer[i]; p < outer[i + 1]; ++p) count += inner[p] >= first && inner[p] <= i;
        rowStart_[static_cast<std::size_t>(i) + 1] = count;
      }
    });
    for (int i = 0; i < n; ++i) rowStart_[i + 1] += rowStart_[i];
    col_.resize(static_cast<std::size_t>(rowStart_[n]));
    val_.resize(static_cast<std::size_t>(rowStart_[n]));
    inverseDiagonal_.resize(static_cast<std::size_t>(n));
    if (scatter_.size() < static_cast<std::size_t>(n)) scatter_.assign(static_cast<std::size_t>(n), 0.0);
    forEachBlock([&](int first, int last) {
      double* row = scatter_.data();  // blocks touch disjoint parts of it
      std::vector<double> diagonal(static_cast<std::size_t>(last - first));
      for (int i = first; i < last; ++i) {
        const int b = rowStart_[i], e = rowStart_[i + 1];
        int q = b;
        for (int p = outer[i]; p < outer[i + 1]; ++p)
          if (inner[p] >= first && inner[p] <= i) {
            col_[q++] = inner[p];
            row[inner[p]] = value[p];
          }
        // L_ik = (A_ik - sum_{j<k} L_ij L_kj) / L_kk over the pattern of row k (rows k done are read as
        // stored, in float: the factor the solve applies).
        for (q = b; q < e - 1; ++q) {
          const int k = col_[q];
          double s = row[k];
          for (int r = rowStart_[k]; r < rowStart_[k + 1] - 1; ++r) s -= row[col_[r]] * val_[r];
          row[k] = s / diagonal[static_cast<std::size_t>(k - first)];
        }
        double d = row[i];
        for (q = b; q < e - 1; ++q) d -= row[col_[q]] * row[col_[q]];
        if (!(d > 0.0)) d = std::abs(row[i]) > 0.0 ? std::abs(row[i]) : 1.0;  // not for an M-matrix
        const double li = std::sqrt(d);
        diagonal[static_cast<std::size_t>(i - first)] = li;
        inverseDiagonal_[static_cast<std::size_t>(i)] = static_cast<float>(1.0 / li);
        for (q = b; q < e; ++q) {
          val_[q] = static_cast<float>(col_[q] == i ? li : row[col_[q]]);
          row[col_[q]] = 0.0;
        }
      }
    });
  }

  /// z = (L L^T)^{-1} r, block by block.
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    forEachBlock([&](int first, int last) {
      for (int i = first; i < last; ++i) {  // L y = r
        z[i] = (r[i] - sparseDot(val_.data(), col_.data(), rowStart_[i], rowStart_[i + 1] - 1, z)) *
               inverseDiagonal_[static_cast<std::size_t>(i)];
      }
      for (int i = last - 1; i >= first; --i) {  // L^T z = y
        const double zi = z[i] * inverseDiagonal_[static_cast<std::size_t>(i)];
        z[i] = zi;
        for (int q = rowStart_[i]; q < rowStart_[i + 1] - 1; ++q) z[col_[q]] -= val_[q] * zi;
      }
    });
  }

  int blocks() const { return static_cast<int>(blockStart_.size()) - 1; }

 private:
  template <class F>
  void forEachBlock(F&& f) const {
    tbb::parallel_for(0, blocks(), [&](int b) {
      f(blockStart_[static_cast<std::size_t>(b)], blockStart_[static_cast<std::size_t>(b) + 1]);
    });
  }

  std::vector<int> blockStart_;
  std::vector<int> rowStart_;
  std::vector<int> col_;
  std::vector<float> val_;
  std::vector<float> inverseDiagonal_;
  std::vector<double> scatter_;  // one row of the factorisation, kept zero between rows
};

}  // namespace mpscave::sim
