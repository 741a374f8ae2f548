#include "mpscave/sim/PressureSolver.hpp"

#include <Eigen/IterativeLinearSolvers>

#include "IncompleteCholesky0.hpp"

namespace mpscave::sim {

std::unique_ptr<PressureSolver> makeCholmodSolver();  // CholmodSolver.cpp

namespace {

/// Eigen's conjugate gradient, preconditioned with a zero-fill incomplete Cholesky factor in the
/// matrix's own (cell) order. The relative tolerance is Eigen's: |b - Ax| / |b|.
class IccgSolver final : public PressureSolver {
 public:
  IccgSolver(double tolerance, int maxIterations) {
    cg_.setTolerance(tolerance);
    cg_.setMaxIterations(maxIterations);
  }
  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) override {
    SolveReport report;
    if (b.squaredNorm() == 0.0) {
      x.setZero();
      report.converged = true;
      return report;
    }
    cg_.compute(a);
    x = cg_.solveWithGuess(b, x);
    report.iterations = static_cast<int>(cg_.iterations());
    report.residual = cg_.error();
    report.converged = cg_.info() == Eigen::Success;
    return report;
  }
  std::string name() const override { return "iccg"; }

 private:
  Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, IncompleteCholesky0> cg_;
};

}  // namespace

std::unique_ptr<PressureSolver> makePressureSolver(SolverKind kind, double tolerance, int maxIterations) {
  if (kind == SolverKind::Cholmod) return makeCholmodSolver();
  return std::make_unique<IccgSolver>(tolerance, maxIterations);
}

}  // namespace mpscave::sim
