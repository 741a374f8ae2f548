// The solver adapter: ICCG and CHOLMOD agree on an MPS-like system; warm start pays; a cluster without
// any Dirichlet particle is detected and handled instead of reaching the solver; results do not depend on
// the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "SimTestSupport.hpp"
#include "mpscave/sim/PressureSolver.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

/// 5-point Laplacian on an n x n grid with Dirichlet boundary: symmetric positive definite M-matrix.
SparseMatrix poisson(int n) {
  std::vector<Eigen::Triplet<double>> t;
  auto id = [n](int i, int j) { return i * n + j; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      t.emplace_back(id(i, j), id(i, j), 4.0);
      if (i > 0) t.emplace_back(id(i, j), id(i - 1, j), -1.0);
      if (i < n - 1) t.emplace_back(id(i, j), id(i + 1, j), -1.0);
      if (j > 0) t.emplace_back(id(i, j), id(i, j - 1), -1.0);
      if (j < n - 1) t.emplace_back(id(i, j), id(i, j + 1), -1.0);
    }
  SparseMatrix a(n * n, n * n);
  a.setFromTriplets(t.begin(), t.end());
  a.makeCompressed();
  return a;
}

}  // namespace

TEST(PressureSolver, IccgAndCholmodAgree) {
  const SparseMatrix a = poisson(40);
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(a.rows(), -1.0, 2.0);
  Eigen::VectorXd x1 = Eigen::VectorXd::Zero(a.rows()), x2 = x1;
  auto iccg = makePressureSolver(SolverKind::Iccg, 1e-10, 1000);
  auto cholmod = makePressureSolver(SolverKind::Cholmod, 1e-10, 1000);
  const SolveReport r1 = iccg->solve(a, b, x1);
  const SolveReport r2 = cholmod->solve(a, b, x2);
  EXPECT_TRUE(r1.converged);
  EXPECT_TRUE(r2.converged);
  EXPECT_GT(r1.iterations, 0);
  EXPECT_LT(r1.residual, 1e-10);
  EXPECT_LT(r2.residual, 1e-12);
  EXPECT_LT((x1 - x2).norm() / x2.norm(), 1e-8);
  EXPECT_EQ(iccg->name(), "iccg");
  EXPECT_EQ(cholmod->name(), "cholmod");
}

TEST(PressureSolver, WarmStartNeedsFewerIterations) {
  const SparseMatrix a = poisson(40);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(a.rows());
  auto iccg = makePressureSolver(SolverKind::Iccg, 1e-6, 1000);
  Eigen::VectorXd cold = Eigen::VectorXd::Zero(a.rows());
  const int coldIterations = iccg->solve(a, b, cold).iterations;
  Eigen::VectorXd warm = cold;
  const Eigen::VectorXd bNext = (1.0 + 1e-4) * b;  // the next step's system differs a little
  const int warmIterations = iccg->solve(a, bNext, warm).iterations;
  EXPECT_LT(warmIterations, coldIterations / 2);
}

TEST(PressureSolver, ReportsNonConvergence) {
  const SparseMatrix a = poisson(40);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(a.rows());
  auto iccg = makePressureSolver(SolverKind::Iccg, 1e-12, 2);
  const SolveReport r = iccg->solve(a, Eigen::VectorXd::Ones(a.rows()), x);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 2);
}

TEST(PressureSolver, ClusterWithoutDirichletIsHandled) {
  // A closed box filled with water has no free surface: every row lacks a Dirichlet neighbour and the
  // matrix would be singular. The simulation must detect this, set P = 0 there and report it.
  Scene s = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
    "time": {"end": 0.01},
    "tank": {"min": [0, 0], "max": [0.2, 0.2], "open": []},
    "fluid": [{"min": [0, 0], "max": [0.2, 0.2]}]
  })",
                       "closed.json");
  auto sim = Simulation::create(s);
  const StepReport r = sim->step();
  EXPECT_GT(r.isolatedParticles, 0u);
  EXPECT_EQ(r.unknowns, 0u);
  // With compressibility on the diagonal the same system is regular and is solved.
  s.compressibility = 1e-6;
  auto regular = Simulation::create(s);
  const StepReport r2 = regular->step();
  EXPECT_EQ(r2.isolatedParticles, 0u);
  EXPECT_GT(r2.unknowns, 0u);
}

TEST(PressureSolver, ResultsDoNotDependOnTheThreadCount) {
  // The preconditioner's blocks come from the row count and the sums from fixed chunks, so one thread and
  // two give the same bits: the solver on a system large enough for two blocks, then whole steps of a
  // dam break with about 13,000 unknowns.
  const SparseMatrix a = poisson(130);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(a.rows(), -1.0, 2.0);
  Eigen::VectorXd x[2];
  int iterations[2];
  Scene scene = test::shippedScene("dam_break_2d.json");
  scene.l0 = 0.0013;
  std::vector<Eigen::Vector3f> positions[2];
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    x[threads - 1] = Eigen::VectorXd::Zero(a.rows());
    iterations[threads - 1] =
        makePressureSolver(SolverKind::Iccg, 1e-8, 1000)->solve(a, b, x[threads - 1]).iterations;
    auto sim = Simulation::create(scene);
    std::size_t unknowns = 0;
    for (int k = 0; k < 8; ++k) unknowns = sim->step().unknowns;
    EXPECT_GT(unknowns, 12000u);
    positions[threads - 1] = sim->snapshot().positions;
  }
  EXPECT_EQ(iterations[0], iterations[1]);
  EXPECT_TRUE(x[0] == x[1]);
  ASSERT_EQ(positions[0].size(), positions[1].size());
  EXPECT_TRUE(positions[0] == positions[1]);
}
