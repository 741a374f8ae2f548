#pragma once
// Symmetric Gauss-Seidel preconditioner M = (D + L) D^{-1} (D + L)^T of each diagonal block of A (block
// Jacobi over SSOR with omega = 1): one forward and one backward sweep over A's own entries, no
// factorisation. Next to deflation (AggregateDeflation.hpp), which takes the smooth error modes, it
// costs less than IC(0) for what it does: under deflation IC(0) saved one iteration in fourteen (2D dam
// break, 5,000 rows) while its factorisation took a quarter of the solve. Blocks as in
// BlockIncompleteCholesky.hpp: contiguous rows, couplings between blocks dropped, blocks applied in
// parallel.

#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <vector>

#include "SparseKernels.hpp"

namespace mpscave::sim {

class BlockSymmetricGaussSeidel {
 public:
  /// `a`: compressed row-major matrix holding both triangles, sorted column indices, nonzero diagonal;
  /// kept by reference until the next compute. `blocks` >= 1 contiguous blocks of (nearly) equal size.
  template <class Matrix>
  void compute(const Matrix& a, int blocks) {
    const int n = static_cast<int>(a.rows());
    outer_ = a.outerIndexPtr();
    inner_ = a.innerIndexPtr();
    value_ = a.valuePtr();
    splitRows(n, blocks, blockStart_);
    lowerBegin_.resize(static_cast<std::size_t>(n));
    diagonalAt_.resize(static_cast<std::size_t>(n));
    upperEnd_.resize(static_cast<std::size_t>(n));
    inverseDiagonal_.resize(static_cast<std::size_t>(n));
    forEachBlock([&](int first, int last) {
      for (int i = first; i < last; ++i) {
        const int* row = inner_ + outer_[i];
        const int* rowEnd = inner_ + outer_[i + 1];
        // Most rows lie inside their block: searched only where they reach out of it.
        lowerBegin_[i] =
            static_cast<int>((*row >= first ? row : std::lower_bound(row, rowEnd, first)) - inner_);
        diagonalAt_[i] = static_cast<int>(std::lower_bound(row, rowEnd, i) - inner_);
        upperEnd_[i] =
            static_cast<int>((rowEnd[-1] < last ? rowEnd : std::lower_bound(row, rowEnd, last)) - inner_);
        inverseDiagonal_[i] = 1.0 / value_[diagonalAt_[i]];
      }
    });
  }

  /// z = M^{-1} r, block by block.
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    forEachBlock([&](int first, int last) {
      for (int i = first; i < last; ++i)  // (D + L) w = r
        z[i] = sweepRow<false>(value_, inner_, lowerBegin_[i], diagonalAt_[i], r[i], z) * inverseDiagonal_[i];
      for (int i = last - 1; i >= first; --i)  // (D + U) z = D w
        z[i] +=
            sweepRow<true>(value_, inner_, diagonalAt_[i] + 1, upperEnd_[i], 0.0, z) * inverseDiagonal_[i];
    });
  }

 private:
  template <class F>
  void forEachBlock(F&& f) const {
    tbb::parallel_for(0, static_cast<int>(blockStart_.size()) - 1, [&](int b) {
      f(blockStart_[static_cast<std::size_t>(b)], blockStart_[static_cast<std::size_t>(b) + 1]);
    });
  }

  const int* outer_ = nullptr;
  const int* inner_ = nullptr;
  const double* value_ = nullptr;
  std::vector<int> blockStart_, lowerBegin_, diagonalAt_, upperEnd_;
  std::vector<double> inverseDiagonal_;
};

}  // namespace mpscave::sim
