#pragma once
// Deflation of the conjugate gradient by aggregates of unknowns (Nicolaides 1987; Saad, Yeung, Erhel &
// Guyomarc'h 2000; Tang, Nabben, Vuik & Erlangga 2009). The columns of Z are the indicator vectors of
// aggregates: a particle with its neighbours, found on the matrix graph by greedy aggregation (Vanek,
// Mandel & Brezina 1996). CG then works in the A-orthogonal complement of span Z, and the smooth error
// modes that a local preconditioner leaves for many iterations (those that vary slowly over the whole
// water body) are solved exactly on the coarse matrix E = Z^T A Z, one unknown per aggregate, factored
// in the aggregates' own order (EnvelopeCholesky.hpp).
//
// Setup runs per slab of rows in parallel: aggregates do not cross slab boundaries (slabs come from the
// row count only, so results do not depend on the thread count).

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <vector>

#include "EnvelopeCholesky.hpp"
#include "SparseKernels.hpp"

namespace mpscave::sim {

class AggregateDeflation {
 public:
  /// `a`: compressed row-major symmetric matrix holding both triangles. Rows without off-diagonal
  /// entries (identity rows) belong to no aggregate. `slabs` >= 1 contiguous row ranges set up in
  /// parallel. Returns false where there is nothing to deflate or the coarse matrix cannot be factored
  /// (the caller then solves without deflation).
  template <class Matrix>
  bool compute(const Matrix& a, int slabs) {
    const int n = static_cast<int>(a.rows());
    splitRows(n, slabs, slabStart_);
    slabs = static_cast<int>(slabStart_.size()) - 1;
    slab_.resize(static_cast<std::size_t>(slabs));
    agg_.resize(static_cast<std::size_t>(n));
    tbb::parallel_for(0, slabs, [&](int s) {
      Slab& slab = slab_[static_cast<std::size_t>(s)];
      slab.first = slabStart_[static_cast<std::size_t>(s)];
      slab.last = slabStart_[static_cast<std::size_t>(s) + 1];
      aggregate(a, slab);
    });
    // Global aggregate numbers: slab by slab.
    int k = 0;
    for (Slab& slab : slab_) {
      slab.offset = k;
      k += slab.count;
    }
    k_ = k;
    if (k_ == 0) return false;
    tbb::parallel_for(0, slabs, [&](int s) {
      const Slab& slab = slab_[static_cast<std::size_t>(s)];
      for (int i = slab.first; i < slab.last; ++i)
        if (agg_[i] >= 0) agg_[i] += slab.offset;
    });
    // Members of each aggregate in row order, then W^T = Z^T A (row c: the sum of the rows of A of c's
    // members) and the lower triangle of E = W^T Z, each slab's aggregates in parallel.
    memberStart_.assign(static_cast<std::size_t>(k_) + 1, 0);
    for (int i = 0; i < n; ++i)
      if (agg_[i] >= 0) ++memberStart_[static_cast<std::size_t>(agg_[i]) + 1];
    for (int c = 0; c < k_; ++c) memberStart_[c + 1] += memberStart_[c];
    members_.resize(static_cast<std::size_t>(memberStart_[k_]));
    {
      std::vector<int> next(memberStart_.begin(), memberStart_.end() - 1);
      for (int i = 0; i < n; ++i)
        if (agg_[i] >= 0) members_[static_cast<std::size_t>(next[agg_[i]]++)] = i;
    }
    if (epoch_ > (1 << 30) - k_) {  // marks are epoch_ + aggregate: start over before they overflow
      for (Scratch& scratch : scratch_) scratch.rows = scratch.aggregates = -1;
      epoch_ = 0;
    }
    tbb::parallel_for(0, slabs, [&](int s) {
      Scratch& scratch = scratch_.local();
      scratch.fit(n, k_);
      restrictMatrix(a, slab_[static_cast<std::size_t>(s)], scratch);
    });
    wtStart_.resize(static_cast<std::size_t>(k_) + 1);
    std::size_t entries = 0, triplets = 0;
    for (const Slab& slab : slab_) {
      entries += slab.wtCol.size();
      triplets += slab.coarse.size();
    }
    wtCol_.resize(entries);
    wtVal_.resize(entries);
    triplets_.clear();
    triplets_.reserve(triplets);
    int base = 0;  // the slab's first entry in W^T
    for (const Slab& slab : slab_) {
      for (int c = 0; c < slab.count; ++c) wtStart_[slab.offset + c] = base + slab.wtStart[c];
      std::copy(slab.wtCol.begin(), slab.wtCol.end(), wtCol_.begin() + base);
      std::copy(slab.wtVal.begin(), slab.wtVal.end(), wtVal_.begin() + base);
      base += static_cast<int>(slab.wtCol.size());
      triplets_.insert(triplets_.end(), slab.coarse.begin(), slab.coarse.end());
    }
    wtStart_[k_] = base;
    epoch_ += k_;
    coarse_.analyse(k_, triplets_);
    return coarse_.factor(triplets_);
  }

  int size() const { return k_; }
  /// The aggregate of a row, or -1.
  int aggregateOf(int row) const { return agg_[static_cast<std::size_t>(row)]; }

  /// g = Z^T v: the sum of v over each aggregate.
  void restrictToCoarse(const Eigen::VectorXd& v, Eigen::VectorXd& g) const {
    g.resize(k_);
    forAggregates([&](int c) {
      double s = 0.0;
      for (int m = memberStart_[c]; m < memberStart_[c + 1]; ++m) s += v[members_[m]];
      g[c] = s;
    });
  }
  /// g = W^T v = Z^T A v.
  void restrictProductToCoarse(const Eigen::VectorXd& v, Eigen::VectorXd& g) const {
    g.resize(k_);
    forAggregates(
        [&](int c) { g[c] = sparseDot(wtVal_.data(), wtCol_.data(), wtStart_[c], wtStart_[c + 1], v); });
  }
  /// g := E^{-1} g.
  void solveCoarse(Eigen::VectorXd& g) const { coarse_.solveInPlace(g); }

 private:
  struct Slab {
    int first = 0, last = 0;      ///< rows
    int count = 0;                ///< aggregates
    int offset = 0;               ///< global number of the first aggregate
    std::vector<int> begin, end;  ///< each row's columns inside the slab
    std::vector<char> fromPassOne;
    std::vector<int> wtStart, wtCol;
    std::vector<double> wtVal;
    std::vector<Eigen::Triplet<double>> coarse;
  };
  /// Per-thread scatter rows. An entry is live where its mark is epoch_ + the aggregate being built, so
  /// the rows are never cleared between aggregates or between solves.
  struct Scratch {
    std::vector<int> mark, coarseMark;
    std::vector<double> sum, coarseSum;
    int rows = -1, aggregates = -1;
    void fit(int n, int k) {
      if (rows < n) {
        mark.assign(static_cast<std::size_t>(n), -1);
        sum.assign(static_cast<std::size_t>(n), 0.0);
        rows = n;
      }
      if (aggregates < k) {
        coarseMark.assign(static_cast<std::size_t>(k), -1);
        coarseSum.assign(static_cast<std::size_t>(k), 0.0);
        aggregates = k;
      }
    }
  };

  /// f(c) for every aggregate, in parallel over ranges of kAggregatesPerTask: an aggregate's work is a few
  /// dozen entries, less than a task of its own costs (the 2D dam break's 344 aggregates, one thread: W^T z
  /// 11.2 us a task each, 5.7 us in ranges).
  template <class F>
  void forAggregates(F&& f) const {
    tbb::parallel_for(tbb::blocked_range<int>(0, k_, kAggregatesPerTask),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int c = r.begin(); c != r.end(); ++c) f(c);
                      });
  }
  static constexpr int kAggregatesPerTask = 256;

  /// Greedy aggregation of one slab on the graph of A (Vanek et al. 1996): (1) a row whose neighbours
  /// are all free becomes an aggregate with them; (2) rows left over join the pass-1 aggregate they are
  /// most strongly coupled to; (3) rows still left form aggregates with their free neighbours.
  /// Numbers the slab's aggregates from 0.
  template <class Matrix>
  void aggregate(const Matrix& a, Slab& slab) {
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    const double* value = a.valuePtr();
    const int first = slab.first, last = slab.last, rows = last - first;
    // Each row's columns inside the slab, [begin, end) (columns are sorted).
    slab.begin.resize(static_cast<std::size_t>(rows));
    slab.end.resize(static_cast<std::size_t>(rows));
    slab.fromPassOne.assign(static_cast<std::size_t>(rows), 0);
    for (int i = first; i < last; ++i) {
      const int* row = inner + outer[i];
      const int* rowEnd = inner + outer[i + 1];
      slab.begin[static_cast<std::size_t>(i - first)] = static_cast<int>(
          (row < rowEnd && *row >= first ? row : std::lower_bound(row, rowEnd, first)) - inner);
      slab.end[static_cast<std::size_t>(i - first)] = static_cast<int>(
          (row < rowEnd && rowEnd[-1] < last ? rowEnd : std::lower_bound(row, rowEnd, last)) - inner);
      agg_[i] = -1;
    }
    auto begin = [&](int i) { return slab.begin[static_cast<std::size_t>(i - first)]; };
    auto end = [&](int i) { return slab.end[static_cast<std::size_t>(i - first)]; };
    int count = 0;
    for (int i = first; i < last; ++i) {
      if (agg_[i] >= 0) continue;
      const int b = begin(i), e = end(i);
      if (e - b < 2) continue;  // no neighbour in the slab: left to passes 2 and 3 (or to none)
      bool free = true;
      for (int p = b; p < e && free; ++p) free = agg_[inner[p]] < 0;
      if (!free) continue;
      for (int p = b; p < e; ++p) {
        agg_[inner[p]] = count;
        slab.fromPassOne[static_cast<std::size_t>(inner[p] - first)] = 1;
      }
      ++count;
    }
    for (int i = first; i < last; ++i) {
      if (agg_[i] >= 0) continue;
      double strongest = 0.0;
      for (int p = begin(i), e = end(i); p < e; ++p)
        if (slab.fromPassOne[static_cast<std::size_t>(inner[p] - first)] && std::abs(value[p]) > strongest) {
          strongest = std::abs(value[p]);
          agg_[i] = agg_[inner[p]];
        }
    }
    for (int i = first; i < last; ++i) {
      if (agg_[i] >= 0) continue;
      const int b = begin(i), e = end(i);
      if (e - b < 2) continue;  // an identity row, or a row whose couplings all leave the slab
      for (int p = b; p < e; ++p)
        if (agg_[inner[p]] < 0) agg_[inner[p]] = count;
      ++count;
    }
    slab.count = count;
  }

  /// Rows of W^T and columns of E's lower triangle for the slab's aggregates.
  template <class Matrix>
  void restrictMatrix(const Matrix& a, Slab& slab, Scratch& scratch) const {
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    const double* value = a.valuePtr();
    slab.wtStart.assign(static_cast<std::size_t>(slab.count) + 1, 0);
    slab.wtCol.clear();
    slab.wtVal.clear();
    slab.coarse.clear();
    std::vector<int> touched, coarseTouched;
    for (int local = 0; local < slab.count; ++local) {
      const int c = slab.offset + local, key = epoch_ + c;
      touched.clear();
      for (int m = memberStart_[c]; m < memberStart_[c + 1]; ++m) {
        const int j = members_[static_cast<std::size_t>(m)];
        for (int p = outer[j]; p < outer[j + 1]; ++p) {
          const int i = inner[p];
          if (scratch.mark[i] != key) {
            scratch.mark[i] = key;
            scratch.sum[i] = 0.0;
            touched.push_back(i);
          }
          scratch.sum[i] += value[p];
        }
      }
      coarseTouched.clear();
      for (int i : touched) {
        slab.wtCol.push_back(i);
        slab.wtVal.push_back(scratch.sum[i]);
        const int d = agg_[i];
        if (d < c) continue;  // not coupled, or above the diagonal (E is symmetric; its lower part kept)
        if (scratch.coarseMark[d] != key) {
          scratch.coarseMark[d] = key;
          scratch.coarseSum[d] = 0.0;
          coarseTouched.push_back(d);
        }
        scratch.coarseSum[d] += scratch.sum[i];
      }
      for (int d : coarseTouched) slab.coarse.emplace_back(d, c, scratch.coarseSum[d]);
      slab.wtStart[static_cast<std::size_t>(local) + 1] = static_cast<int>(slab.wtCol.size());
    }
  }

  int k_ = 0;
  int epoch_ = 0;
  std::vector<int> slabStart_;
  std::vector<Slab> slab_;
  std::vector<int> agg_;
  std::vector<int> memberStart_, members_;
  std::vector<int> wtStart_, wtCol_;
  std::vector<double> wtVal_;
  tbb::enumerable_thread_specific<Scratch> scratch_;
  std::vector<Eigen::Triplet<double>> triplets_;
  EnvelopeCholesky coarse_;
};

}  // namespace mpscave::sim
