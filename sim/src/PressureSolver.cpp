#include "mpscave/sim/PressureSolver.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <type_traits>
#include <vector>

#include "AggregateDeflation.hpp"
#include "BlockIncompleteCholesky.hpp"
#include "BlockSymmetricGaussSeidel.hpp"
#include "Parallel.hpp"
#include "SparseKernels.hpp"

namespace mpscave::sim {

std::unique_ptr<PressureSolver> makeCholmodSolver();  // CholmodSolver.cpp

namespace {

/// Preconditioned conjugate gradient, every pass parallel (TBB), optionally deflated by aggregates
/// (AggregateDeflation.hpp: Saad et al. 2000's deflated CG, p kept A-orthogonal to the aggregates'
/// indicator vectors). Sums are taken over fixed chunks of rows and added in chunk order, and the blocks
/// and slabs depend on the row count only, so the result does not depend on the number of threads. Stops
/// when |b - Ax| / |b| <= tolerance.
template <class Preconditioner, bool kDeflated>
class ConjugateGradientSolver final : public PressureSolver {
 public:
  ConjugateGradientSolver(std::string name, double tolerance, int maxIterations)
      : name_(std::move(name)), tolerance_(tolerance), maxIterations_(maxIterations) {}

  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) override {
    SolveReport report;
    const Eigen::Index n = a.rows();
    const double bb = dot(b, b);
    if (bb == 0.0) {
      x.setZero();
      report.converged = true;
      return report;
    }
    const auto setupStart = std::chrono::steady_clock::now();
    if constexpr (kGaussSeidel)
      preconditioner_.compute(a, blocksFor(n), chunksFor(n));
    else
      preconditioner_.compute(a, blocksFor(n));
    const bool deflate = kDeflated && deflation_.compute(a, slabsFor(n));
    report.setupSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - setupStart).count();
    r_.resize(n);
    z_.resize(n);
    p_.resize(n);
    q_.resize(n);
    const double threshold = tolerance_ * tolerance_ * bb;
    // r = b - A x
    double rr = chunkSum(n, [&](Eigen::Index i) {
      r_[i] = b[i] - rowTimes(a, x, i);
      return r_[i] * r_[i];
    });
    int iteration = 0;
    if (deflate && rr > threshold) {  // x += Z E^-1 Z^T r: the residual then has no part along Z
      deflation_.restrictToCoarse(r_, coarse_);
      deflation_.solveCoarse(coarse_);
      forChunks(n, [&](Eigen::Index i) { x[i] += coarseValue(deflate, i); });
      rr = chunkSum(n, [&](Eigen::Index i) {
        r_[i] = b[i] - rowTimes(a, x, i);
        return r_[i] * r_[i];
      });
    }
    if (rr > threshold) {
      double rz = precondition();
      projectCoarse(deflate);
      forChunks(n, [&](Eigen::Index i) { p_[i] = z_[i] - coarseValue(deflate, i); });
      const bool inSweep = residualInSweep();
      while (iteration < maxIterations_) {
        const double pq = chunkSum(n, [&](Eigen::Index i) {
          q_[i] = rowTimes(a, p_, i);
          return p_[i] * q_[i];
        });
        const double alpha = rz / pq;
        ++iteration;
        double rzNext = 0.0;
        if (inSweep) {  // x += alpha p follows in p's update, or here at the end
          if constexpr (kGaussSeidel) {
            rr = preconditioner_.forward(r_, q_, alpha, z_);
            if (!(rr > threshold)) {
              forChunks(n, [&](Eigen::Index i) { x[i] += alpha * p_[i]; });
              break;
            }
            rzNext = preconditioner_.backward(r_, z_);
          }
        } else {
          rr = chunkSum(n, [&](Eigen::Index i) {
            x[i] += alpha * p_[i];
            r_[i] -= alpha * q_[i];
            return r_[i] * r_[i];
          });
          if (!(rr > threshold)) break;
          rzNext = precondition();
        }
        const double beta = rzNext / rz;
        rz = rzNext;
        projectCoarse(deflate);
        auto nextDirection = [&](Eigen::Index i) { p_[i] = z_[i] + beta * p_[i] - coarseValue(deflate, i); };
        if (inSweep)
          forChunks(n, [&](Eigen::Index i) {
            x[i] += alpha * p_[i];
            nextDirection(i);
          });
        else
          forChunks(n, nextDirection);
      }
    }
    report.iterations = iteration;
    report.residual = std::sqrt(rr / bb);
    report.converged = rr <= threshold;
    return report;
  }
  std::string name() const override { return name_; }

 private:
  static constexpr Eigen::Index kChunk = 2048;

  /// Preconditioner blocks: the largest power of two with at least 6,000 rows each, at most 16. Each cut
  /// costs iterations (3D dam break, 30,000 rows: 31.7 mean iterations whole, 41 in four blocks) and
  /// buys parallel triangular solves (there: 1.8 ms per iteration whole, 0.7 ms in four blocks on two
  /// threads); small systems stay whole. A count from the rows alone keeps runs thread-count independent.
  static int blocksFor(Eigen::Index rows) { return powerOfTwoParts(rows, 6000); }
  /// Chunks of the coloured Gauss-Seidel sweeps (BlockSymmetricGaussSeidel.hpp), which drop no coupling:
  /// at least 2,000 rows each, so four and more (two in parallel per colour) from 8,000 rows on; chunks
  /// thinner than the couplings' reach fall back to the blocks above.
  static int chunksFor(Eigen::Index rows) { return powerOfTwoParts(rows, 2000); }
  /// Deflation's setup slabs (aggregates stay inside one): at least 3,000 rows each, so that systems of
  /// 6,000 rows and more set up on two threads (flood_room knee-deep, 11,500 rows: 2.4 -> 1.7 ms). Rows
  /// in cell order make a slab a layer of the domain; thinner ones cut aggregates in thin water.
  static int slabsFor(Eigen::Index rows) { return powerOfTwoParts(rows, 3000); }
  /// The largest power of two, at most 16, that leaves at least `minimum` rows per part.
  static int powerOfTwoParts(Eigen::Index rows, Eigen::Index minimum) {
    int parts = 1;
    while (parts < 16 && rows / (2 * parts) >= minimum) parts *= 2;
    return parts;
  }

  static constexpr bool kGaussSeidel = std::is_same_v<Preconditioner, BlockSymmetricGaussSeidel>;

  /// z = M^{-1} r; returns r . z (the Gauss-Seidel sums it in its backward sweep).
  double precondition() {
    if constexpr (kGaussSeidel) {
      return preconditioner_.apply(r_, z_);
    } else {
      preconditioner_.apply(r_, z_);
      return dot(r_, z_);
    }
  }
  /// Whether r -= alpha q runs inside the Gauss-Seidel's forward sweep: with its coloured sweeps (8,000
  /// rows and more), where that saves a pass over r and q an iteration, and on two threads a parallel
  /// region (2D dam break, 16,000 fluid, one thread: the iterations 6.08-6.14 -> 5.79-5.88 ms a step). In
  /// one block the sweep is bound by its own arithmetic and the separate pass, with x's update, costs
  /// less (4,800 fluid, 6,000 rows: 2.14-2.19 -> 2.22-2.24 ms fused; x's update moved to p's pass alone
  /// cost 1-3 %).
  bool residualInSweep() const {
    if constexpr (kGaussSeidel)
      return preconditioner_.coloured();
    else
      return false;
  }
  /// coarse_ := E^{-1} W^T z (the part of z that p must not have), or nothing without deflation.
  void projectCoarse(bool deflate) {
    if (!deflate) return;
    deflation_.restrictProductToCoarse(z_, coarse_);
    deflation_.solveCoarse(coarse_);
  }
  /// (Z coarse_)_i: the coarse value of row i's aggregate, or 0 without deflation.
  double coarseValue(bool deflate, Eigen::Index i) const {
    if (!kDeflated || !deflate) return 0.0;
    const int c = deflation_.aggregateOf(static_cast<int>(i));
    return c >= 0 ? coarse_[c] : 0.0;
  }

  static double rowTimes(const SparseMatrix& a, const Eigen::VectorXd& v, Eigen::Index i) {
    return sparseDot(a.valuePtr(), a.innerIndexPtr(), a.outerIndexPtr()[i], a.outerIndexPtr()[i + 1], v);
  }
  template <class F>
  static void forChunks(Eigen::Index n, F&& f) {
    if (oneThread()) {
      for (Eigen::Index i = 0; i < n; ++i) f(i);
      return;
    }
    tbb::parallel_for(Eigen::Index(0), (n + kChunk - 1) / kChunk, [&](Eigen::Index c) {
      for (Eigen::Index i = c * kChunk, e = std::min(n, (c + 1) * kChunk); i < e; ++i) f(i);
    });
  }
  /// Sum of f(i) over [0, n): per chunk in parallel, then the chunks in order (deterministic).
  template <class F>
  double chunkSum(Eigen::Index n, F&& f) {
    partial_.assign(static_cast<std::size_t>((n + kChunk - 1) / kChunk), 0.0);
    auto chunk = [&](Eigen::Index c) {
      double s = 0.0;
      for (Eigen::Index i = c * kChunk, e = std::min(n, (c + 1) * kChunk); i < e; ++i) s += f(i);
      partial_[static_cast<std::size_t>(c)] = s;
    };
    const auto chunks = static_cast<Eigen::Index>(partial_.size());
    if (oneThread())  // the same chunks, summed in the same order
      for (Eigen::Index c = 0; c < chunks; ++c) chunk(c);
    else
      tbb::parallel_for(Eigen::Index(0), chunks, chunk);
    double s = 0.0;
    for (double v : partial_) s += v;
    return s;
  }
  double dot(const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    return chunkSum(u.size(), [&](Eigen::Index i) { return u[i] * v[i]; });
  }

  std::string name_;
  double tolerance_;
  int maxIterations_;
  Preconditioner preconditioner_;
  AggregateDeflation deflation_;
  Eigen::VectorXd r_, z_, p_, q_, coarse_;
  std::vector<double> partial_;
};

}  // namespace

std::unique_ptr<PressureSolver> makePressureSolver(SolverKind kind, double tolerance, int maxIterations) {
  switch (kind) {
    case SolverKind::Cholmod:
      return makeCholmodSolver();
    case SolverKind::Iccg:
      return std::make_unique<ConjugateGradientSolver<BlockIncompleteCholesky, false>>("iccg", tolerance,
                                                                                       maxIterations);
    case SolverKind::DeflatedCg:
      break;
  }
  return std::make_unique<ConjugateGradientSolver<BlockSymmetricGaussSeidel, true>>("deflated-cg", tolerance,
                                                                                    maxIterations);
}

}  // namespace mpscave::sim
