#include "mpscave/sim/PressureSolver.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "BlockIncompleteCholesky.hpp"

namespace mpscave::sim {

std::unique_ptr<PressureSolver> makeCholmodSolver();  // CholmodSolver.cpp

namespace {

/// Preconditioned conjugate gradient with a block incomplete Cholesky preconditioner, every pass parallel
/// (TBB). Sums are taken over fixed chunks of rows and added in chunk order, and the blocks depend on the
/// row count only, so the result does not depend on the number of threads. Stops when
/// |b - Ax| / |b| <= tolerance.
class IccgSolver final : public PressureSolver {
 public:
  IccgSolver(double tolerance, int maxIterations) : tolerance_(tolerance), maxIterations_(maxIterations) {}

  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) override {
    SolveReport report;
    const Eigen::Index n = a.rows();
    const double bb = dot(b, b);
    if (bb == 0.0) {
      x.setZero();
      report.converged = true;
      return report;
    }
    preconditioner_.compute(a, blocksFor(n));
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
    if (rr > threshold) {
      preconditioner_.apply(r_, z_);
      p_ = z_;
      double rz = dot(r_, z_);
      while (iteration < maxIterations_) {
        const double pq = chunkSum(n, [&](Eigen::Index i) {
          q_[i] = rowTimes(a, p_, i);
          return p_[i] * q_[i];
        });
        const double alpha = rz / pq;
        rr = chunkSum(n, [&](Eigen::Index i) {
          x[i] += alpha * p_[i];
          r_[i] -= alpha * q_[i];
          return r_[i] * r_[i];
        });
        ++iteration;
        if (!(rr > threshold)) break;
        preconditioner_.apply(r_, z_);
        const double rzNext = dot(r_, z_);
        const double beta = rzNext / rz;
        rz = rzNext;
        forChunks(n, [&](Eigen::Index i) { p_[i] = z_[i] + beta * p_[i]; });
      }
    }
    report.iterations = iteration;
    report.residual = std::sqrt(rr / bb);
    report.converged = rr <= threshold;
    return report;
  }
  std::string name() const override { return "iccg"; }

 private:
  static constexpr Eigen::Index kChunk = 2048;

  /// Preconditioner blocks: the largest power of two with at least 6,000 rows each, at most 16. Each cut
  /// costs iterations (3D dam break, 30,000 rows: 31.7 mean iterations whole, 41 in four blocks) and
  /// buys parallel triangular solves (there: 1.8 ms per iteration whole, 0.7 ms in four blocks on two
  /// threads); small systems stay whole. A count from the rows alone keeps runs thread-count independent.
  static int blocksFor(Eigen::Index rows) {
    int blocks = 1;
    while (blocks < 16 && rows / (2 * blocks) >= 6000) blocks *= 2;
    return blocks;
  }

  static double rowTimes(const SparseMatrix& a, const Eigen::VectorXd& v, Eigen::Index i) {
    const int* inner = a.innerIndexPtr();
    const double* value = a.valuePtr();
    double s = 0.0;
    for (int k = a.outerIndexPtr()[i]; k < a.outerIndexPtr()[i + 1]; ++k) s += value[k] * v[inner[k]];
    return s;
  }
  template <class F>
  static void forChunks(Eigen::Index n, F&& f) {
    tbb::parallel_for(Eigen::Index(0), (n + kChunk - 1) / kChunk, [&](Eigen::Index c) {
      for (Eigen::Index i = c * kChunk, e = std::min(n, (c + 1) * kChunk); i < e; ++i) f(i);
    });
  }
  /// Sum of f(i) over [0, n): per chunk in parallel, then the chunks in order (deterministic).
  template <class F>
  double chunkSum(Eigen::Index n, F&& f) {
    partial_.assign(static_cast<std::size_t>((n + kChunk - 1) / kChunk), 0.0);
    tbb::parallel_for(Eigen::Index(0), static_cast<Eigen::Index>(partial_.size()), [&](Eigen::Index c) {
      double s = 0.0;
      for (Eigen::Index i = c * kChunk, e = std::min(n, (c + 1) * kChunk); i < e; ++i) s += f(i);
      partial_[static_cast<std::size_t>(c)] = s;
    });
    double s = 0.0;
    for (double v : partial_) s += v;
    return s;
  }
  double dot(const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    return chunkSum(u.size(), [&](Eigen::Index i) { return u[i] * v[i]; });
  }

  double tolerance_;
  int maxIterations_;
  BlockIncompleteCholesky preconditioner_;
  Eigen::VectorXd r_, z_, p_, q_;
  std::vector<double> partial_;
};

}  // namespace

std::unique_ptr<PressureSolver> makePressureSolver(SolverKind kind, double tolerance, int maxIterations) {
  if (kind == SolverKind::Cholmod) return makeCholmodSolver();
  return std::make_unique<IccgSolver>(tolerance, maxIterations);
}

}  // namespace mpscave::sim
