#pragma once
// Symmetric Gauss-Seidel preconditioner M = (D + L) D^{-1} (D + L)^T (SSOR with omega = 1): one forward
// and one backward sweep over A's own entries, no factorisation. Next to deflation
// (AggregateDeflation.hpp), which takes the smooth error modes, it costs less than IC(0) for what it
// does: under deflation IC(0) saved one iteration in fourteen (2D dam break, 5,000 rows) while its
// factorisation took a quarter of the solve.
//
// In parallel, two ways, both over contiguous ranges of rows (which in cell order are slabs of the
// domain). Coloured (preferred): four or more chunks, each coupled only to the chunks next to it, swept
// in the order even chunks, then odd chunks: the Gauss-Seidel of A with its rows in that order, no
// coupling dropped, the chunks of one colour in parallel (knee-deep flood_room, 9,000 rows: the
// iterations of the whole matrix, 6.4, where two blocks took 7.4). Blocks (where chunks that thin would
// couple further): block Jacobi over SGS, couplings between blocks dropped, as in
// BlockIncompleteCholesky.hpp.

#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "SparseKernels.hpp"

namespace mpscave::sim {

class BlockSymmetricGaussSeidel {
 public:
  /// `a`: compressed row-major matrix holding both triangles, sorted column indices, nonzero diagonal;
  /// kept by reference until the next compute. Coloured in `chunks` (>= 4, even) contiguous chunks of
  /// (nearly) equal size where each couples only to its neighbours, else in `blocks` >= 1 blocks.
  template <class Matrix>
  void compute(const Matrix& a, int blocks, int chunks = 0) {
    const int n = static_cast<int>(a.rows());
    outer_ = a.outerIndexPtr();
    inner_ = a.innerIndexPtr();
    coloured_ = chunks >= 4 && chunks % 2 == 0 && n / chunks > 0;
    if (coloured_) {
      splitRows(n, chunks, blockStart_);
      coloured_ = chunksCoupleOnlyToNeighbours();
    }
    if (!coloured_) splitRows(n, blocks, blockStart_);
    lowerBegin_.resize(static_cast<std::size_t>(n));
    diagonalAt_.resize(static_cast<std::size_t>(n));
    upperEnd_.resize(static_cast<std::size_t>(n));
    inverseDiagonal_.resize(static_cast<std::size_t>(n));
    scaled_.resize(static_cast<std::size_t>(a.nonZeros()));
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
        // The row scaled by 1 / a_ii: no multiply on the chain from row to row (the sweeps skip a_ii). In
        // float: M only has to stay fixed and positive definite for the conjugate gradient (A itself is
        // read in double), and the sweeps then read 8 bytes an entry, not 12 (2D dam break: the solve
        // 2.104-2.107 -> 2.083-2.087 ms, the same 13.8 iterations; 3D: half of the copy's 7 MB).
        const double inverse = 1.0 / a.valuePtr()[diagonalAt_[i]];
        inverseDiagonal_[i] = inverse;
        for (int p = outer_[i]; p < outer_[i + 1]; ++p)
          scaled_[p] = static_cast<float>(a.valuePtr()[p] * inverse);
      }
    });
  }

  /// Whether compute() chose the coloured sweeps (for tests and reports).
  bool coloured() const { return coloured_; }

  /// z = M^{-1} r; returns r . z (backward()).
  double apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    sweepForward<false>(r, r, 0.0, z);
    return backward(r, z);
  }

  /// The first half of apply(), (D + L) w = r, into z, with each r_i first made r_i - alpha q_i as the
  /// sweep reaches it: the conjugate gradient's residual update, whose own pass over r and q (and x and p)
  /// is saved. Returns r . r of the new residual, summed per block or chunk, then the parts in row order,
  /// so that it does not depend on the thread count.
  double forward(Eigen::VectorXd& r, const Eigen::VectorXd& q, double alpha, Eigen::VectorXd& z) const {
    return sweepForward<true>(r, q, alpha, z);
  }

  /// The second half of apply(), (D + U) z = D w, on forward()'s w in z; returns r . z, summed as each z_i
  /// becomes final (the conjugate gradient's pass over r and z saved).
  double backward(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    partial_.assign(blockStart_.size() - 1, 0.0);
    const float* value = scaled_.data();
    auto sweep = [&](int first, int last, auto afterOthers) {  // a std::bool_constant
      double previous = 0.0, rz = 0.0;
      for (int i = last - 1; i >= first; --i) {
        double rhs = 0.0;
        if constexpr (decltype(afterOthers)::value) rhs = -others(value, i, z);
        z[i] = previous =
            z[i] + sweepRow<true>(value, inner_, diagonalAt_[i] + 1, upperEnd_[i], rhs, z, i + 1, previous);
        rz += r[i] * previous;
      }
      partial_[blockOf(first)] = rz;
    };
    forEachPart(1, sweep);  // in reverse order: the neighbouring chunks come before the even rows
    return sumOfParts();
  }

 private:
  /// Whether every row of chunk c (blockStart_'s ranges) has its columns in chunks c - 1 .. c + 1.
  bool chunksCoupleOnlyToNeighbours() const {
    const std::vector<int>& start = blockStart_;
    const int chunks = static_cast<int>(start.size()) - 1;
    std::vector<std::uint8_t> ok(static_cast<std::size_t>(chunks), 1);
    tbb::parallel_for(0, chunks, [&](int c) {
      const int low = start[static_cast<std::size_t>(std::max(0, c - 1))];
      const int high = start[static_cast<std::size_t>(std::min(chunks, c + 2))];
      for (int i = start[static_cast<std::size_t>(c)]; i < start[static_cast<std::size_t>(c) + 1]; ++i)
        if (outer_[i + 1] > outer_[i] && (inner_[outer_[i]] < low || inner_[outer_[i + 1] - 1] >= high)) {
          ok[static_cast<std::size_t>(c)] = 0;
          return;
        }
    });
    return std::all_of(ok.begin(), ok.end(), [](std::uint8_t v) { return v != 0; });
  }

  /// forward() with kUpdate (R non-const), the plain forward sweep of apply() without (returns 0).
  template <bool kUpdate, class R>
  double sweepForward(R& r, const Eigen::VectorXd& q, double alpha, Eigen::VectorXd& z) const {
    partial_.assign(blockStart_.size() - 1, 0.0);
    const float* value = scaled_.data();
    auto sweep = [&](int first, int last, auto afterOthers) {  // a std::bool_constant
      double previous = 0.0, rr = 0.0;                         // previous: the row solved last
      for (int i = first; i < last; ++i) {
        double ri = r[i];
        if constexpr (kUpdate) {
          ri -= alpha * q[i];
          r[i] = ri;
          rr += ri * ri;
        }
        double rhs = ri * inverseDiagonal_[i];
        if constexpr (decltype(afterOthers)::value) rhs -= others(value, i, z);
        z[i] = previous =
            sweepRow<false>(value, inner_, lowerBegin_[i], diagonalAt_[i], rhs, z, i - 1, previous);
      }
      partial_[blockOf(first)] = rr;
    };
    forEachPart(0, sweep);  // the neighbouring chunks, of the other colour, come before an odd row
    return sumOfParts();
  }

  /// The coloured sweeps' couplings of row i to the chunks of the other colour. A row's entries: [outer,
  /// lowerBegin) in the chunk before, [lowerBegin, diagonalAt) and (diagonalAt, upperEnd) in its own,
  /// [upperEnd, outer + 1) in the chunk after. Most rows have none (the chunk's inside); without colours
  /// they are the couplings the blocks drop.
  double others(const float* value, int i, const Eigen::VectorXd& v) const {
    if (lowerBegin_[i] == outer_[i] && upperEnd_[i] == outer_[i + 1]) return 0.0;
    return sparseDot(value, inner_, outer_[i], lowerBegin_[i], v) +
           sparseDot(value, inner_, upperEnd_[i], outer_[i + 1], v);
  }

  double sumOfParts() const {
    double s = 0.0;
    for (double part : partial_) s += part;
    return s;
  }

  /// The block or chunk that starts at row `first`.
  std::size_t blockOf(int first) const {
    return static_cast<std::size_t>(std::lower_bound(blockStart_.begin(), blockStart_.end(), first) -
                                    blockStart_.begin());
  }

  /// sweep(first, last, afterOthers) over the coloured chunks, those of colour `firstColour` first
  /// (std::false_type: their couplings to the other colour are not yet solved) and then the others
  /// (std::true_type), or over the blocks (std::false_type: their couplings outside are dropped).
  template <class Sweep>
  void forEachPart(int firstColour, Sweep&& sweep) const {
    if (coloured_) {
      forEachChunkOf(firstColour, [&](int first, int last) { sweep(first, last, std::false_type{}); });
      forEachChunkOf(1 - firstColour, [&](int first, int last) { sweep(first, last, std::true_type{}); });
    } else {
      forEachBlock([&](int first, int last) { sweep(first, last, std::false_type{}); });
    }
  }

  template <class F>
  void forEachChunkOf(int colour, F&& f) const {
    const int chunks = static_cast<int>(blockStart_.size()) - 1;
    tbb::parallel_for(0, (chunks - colour + 1) / 2, [&](int k) {
      const auto b = static_cast<std::size_t>(2 * k + colour);
      f(blockStart_[b], blockStart_[b + 1]);
    });
  }

  template <class F>
  void forEachBlock(F&& f) const {
    tbb::parallel_for(0, static_cast<int>(blockStart_.size()) - 1, [&](int b) {
      f(blockStart_[static_cast<std::size_t>(b)], blockStart_[static_cast<std::size_t>(b) + 1]);
    });
  }

  const int* outer_ = nullptr;
  const int* inner_ = nullptr;
  std::vector<int> blockStart_, lowerBegin_, diagonalAt_, upperEnd_;
  std::vector<float> scaled_;  // A's entries, row i's times 1 / a_ii, rounded to float
  std::vector<double> inverseDiagonal_;
  bool coloured_ = false;
  mutable std::vector<double> partial_;  // each block's or chunk's part of the last sweep's sum
};

}  // namespace mpscave::sim
