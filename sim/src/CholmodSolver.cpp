// The only translation unit that includes SuiteSparse (through Eigen's CHOLMOD wrapper).
#include <Eigen/CholmodSupport>
#include <chrono>

#include "mpscave/sim/PressureSolver.hpp"

namespace mpscave::sim {
namespace {

class CholmodSolver final : public PressureSolver {
 public:
  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) override {
    SolveReport report;
    // CHOLMOD takes column-major storage; A is symmetric, so its row-major storage is A^T = A.
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int>> colMajor(
        a.rows(), a.cols(), a.nonZeros(), a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr());
    const auto setupStart = std::chrono::steady_clock::now();
    llt_.compute(colMajor);
    report.setupSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - setupStart).count();
    if (llt_.info() != Eigen::Success) return report;
    x = llt_.solve(b);
    const double bn = b.norm();
    report.residual = bn > 0 ? (b - a * x).norm() / bn : 0.0;
    report.converged = llt_.info() == Eigen::Success && std::isfinite(report.residual);
    return report;
  }
  std::string name() const override { return "cholmod"; }

 private:
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double, Eigen::ColMajor, int>, Eigen::Lower> llt_;
};

}  // namespace

std::unique_ptr<PressureSolver> makeCholmodSolver() {
  return std::make_unique<CholmodSolver>();
}

}  // namespace mpscave::sim
