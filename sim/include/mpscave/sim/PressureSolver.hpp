#pragma once
// The one adapter in front of the linear solvers of the pressure Poisson equation. Only its .cpp files
// include solver libraries (SuiteSparse's CHOLMOD is confined to CholmodSolver.cpp).

#include <Eigen/SparseCore>
#include <memory>
#include <string>

#include "mpscave/sim/Scene.hpp"

namespace mpscave::sim {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

struct SolveReport {
  int iterations = 0;     ///< CG iterations (0 for a direct solve)
  double residual = 0.0;  ///< |b - Ax| / |b| reached
  bool converged = false;
  double setupSeconds = 0.0;  ///< preconditioner and deflation (CG) or factorisation (CHOLMOD)
};

/// Solves A x = b for a symmetric positive definite A. Not thread-safe; one per simulation.
class PressureSolver {
 public:
  virtual ~PressureSolver() = default;
  /// x holds the warm start on entry and the solution on exit.
  virtual SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) = 0;
  virtual std::string name() const = 0;
};

/// kind deflated-cg: conjugate gradient with a symmetric Gauss-Seidel preconditioner, deflated by
/// aggregates of neighbouring unknowns; kind iccg: conjugate gradient with an incomplete Cholesky
/// preconditioner; both stop at `tolerance` relative residual or after maxIterations. Kind cholmod:
/// SuiteSparse CHOLMOD's Cholesky factorisation.
std::unique_ptr<PressureSolver> makePressureSolver(SolverKind kind, double tolerance, int maxIterations);

}  // namespace mpscave::sim
