// The solver adapter: the conjugate gradients (deflated and ICCG) and CHOLMOD agree on an MPS-like
// system; deflation cuts the iterations; warm start pays; a cluster without any Dirichlet particle is
// detected and handled instead of reaching the solver; results do not depend on the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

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

const SolverKind kIterative[] = {SolverKind::DeflatedCg, SolverKind::Iccg};

}  // namespace

TEST(PressureSolver, ConjugateGradientsAndCholmodAgree) {
  // Two separate clusters and identity rows (what the simulation makes of excluded particles) in one
  // system: the deflation's aggregates must skip the identity rows and stay inside each cluster.
  const SparseMatrix block = poisson(40);
  const Eigen::Index m = block.rows(), identities = 7;
  std::vector<Eigen::Triplet<double>> t;
  for (int copy = 0; copy < 2; ++copy)
    for (int k = 0; k < block.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(block, k); it; ++it)
        t.emplace_back(copy * (m + identities) + it.row(), copy * (m + identities) + it.col(),
                       (copy + 1) * it.value());
  for (Eigen::Index k = 0; k < identities; ++k) t.emplace_back(m + k, m + k, 1.0);
  SparseMatrix a(2 * m + identities, 2 * m + identities);
  a.setFromTriplets(t.begin(), t.end());
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(a.rows(), -1.0, 2.0);
  auto cholmod = makePressureSolver(SolverKind::Cholmod, 1e-10, 1000);
  Eigen::VectorXd exact = Eigen::VectorXd::Zero(a.rows());
  const SolveReport direct = cholmod->solve(a, b, exact);
  EXPECT_TRUE(direct.converged);
  EXPECT_LT(direct.residual, 1e-12);
  EXPECT_EQ(cholmod->name(), "cholmod");
  for (SolverKind kind : kIterative) {
    auto solver = makePressureSolver(kind, 1e-10, 1000);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(a.rows());
    const SolveReport r = solver->solve(a, b, x);
    EXPECT_EQ(solver->name(), toString(kind));
    EXPECT_TRUE(r.converged) << toString(kind);
    EXPECT_GT(r.iterations, 0) << toString(kind);
    EXPECT_LT(r.residual, 1e-10) << toString(kind);
    EXPECT_LT((x - exact).norm() / exact.norm(), 1e-8) << toString(kind);
  }
}

TEST(PressureSolver, DeflationCutsTheIterations) {
  // The iterations an incomplete factorisation needs grow with the system's width (its slow modes span
  // the whole domain); the aggregates take those modes. 10,000 and 40,000 unknowns, tolerance 1e-6:
  // deflation needs less than half of ICCG's iterations, and grows less with the size.
  int iterations[2][2];
  for (int size = 0; size < 2; ++size) {
    const SparseMatrix a = poisson(size == 0 ? 100 : 200);
    const Eigen::VectorXd b = Eigen::VectorXd::Ones(a.rows());
    for (int k = 0; k < 2; ++k) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero(a.rows());
      const SolveReport r = makePressureSolver(kIterative[k], 1e-6, 2000)->solve(a, b, x);
      EXPECT_TRUE(r.converged);
      iterations[size][k] = r.iterations;
    }
  }
  for (int size = 0; size < 2; ++size) EXPECT_LT(2 * iterations[size][0], iterations[size][1]) << size;
  EXPECT_LT(iterations[1][0] - iterations[0][0], iterations[1][1] - iterations[0][1]);
}

TEST(PressureSolver, WarmStartNeedsFewerIterations) {
  const SparseMatrix a = poisson(40);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(a.rows());
  for (SolverKind kind : kIterative) {
    auto solver = makePressureSolver(kind, 1e-6, 1000);
    Eigen::VectorXd cold = Eigen::VectorXd::Zero(a.rows());
    const int coldIterations = solver->solve(a, b, cold).iterations;
    Eigen::VectorXd warm = cold;
    const Eigen::VectorXd bNext = (1.0 + 1e-4) * b;  // the next step's system differs a little
    const int warmIterations = solver->solve(a, bNext, warm).iterations;
    EXPECT_LT(2 * warmIterations, coldIterations) << toString(kind);
  }
}

TEST(PressureSolver, ReportsNonConvergence) {
  const SparseMatrix a = poisson(40);
  for (SolverKind kind : kIterative) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(a.rows());
    const SolveReport r = makePressureSolver(kind, 1e-12, 2)->solve(a, Eigen::VectorXd::Ones(a.rows()), x);
    EXPECT_FALSE(r.converged) << toString(kind);
    EXPECT_EQ(r.iterations, 2) << toString(kind);
  }
}

TEST(PressureSolver, StopsWhereTheResidualFirstReachesTheTolerance) {
  // The tolerance is on the residual |b - Ax| / |b|: a solver stops at the first iteration where it is
  // reached (here: none of the eight iterations before it), and reports it, whatever it updates on the
  // way. Two preconditioner blocks (22,500 rows), a warm start and a right-hand side that are not smooth.
  const SparseMatrix a = poisson(150);
  Eigen::VectorXd b(a.rows()), start(a.rows());
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    b[i] = 1.0 + std::sin(0.37 * static_cast<double>(i));
    start[i] = 50.0 * std::cos(0.11 * static_cast<double>(i));
  }
  const double tolerance = 1e-6;
  for (SolverKind kind : kIterative) {
    auto trueResidual = [&](int maxIterations, SolveReport& report) {
      Eigen::VectorXd x = start;
      report = makePressureSolver(kind, tolerance, maxIterations)->solve(a, b, x);
      return (b - a * x).norm() / b.norm();
    };
    SolveReport done;
    trueResidual(1000, done);
    ASSERT_TRUE(done.converged) << toString(kind);
    ASSERT_GT(done.iterations, 3) << toString(kind);
    for (int k = std::max(1, done.iterations - 8); k <= done.iterations; ++k) {
      SolveReport r;
      const double residual = trueResidual(k, r);
      EXPECT_EQ(r.iterations, k) << toString(kind);
      EXPECT_NEAR(r.residual, residual, 1e-3 * residual) << toString(kind) << " after " << k;
      if (k < done.iterations) {
        EXPECT_GT(residual, tolerance) << toString(kind) << " went on after reaching it at " << k;
        EXPECT_FALSE(r.converged) << toString(kind) << " after " << k;
      } else {
        EXPECT_LE(residual, tolerance) << toString(kind);
        EXPECT_TRUE(r.converged) << toString(kind);
      }
    }
  }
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
  Eigen::VectorXd x[2][2];
  int iterations[2][2];
  Scene scene = test::shippedScene("dam_break_2d.json");
  scene.l0 = 0.0013;
  std::vector<Eigen::Vector3f> positions[2];
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    for (int k = 0; k < 2; ++k) {
      x[k][threads - 1] = Eigen::VectorXd::Zero(a.rows());
      iterations[k][threads - 1] =
          makePressureSolver(kIterative[k], 1e-8, 1000)->solve(a, b, x[k][threads - 1]).iterations;
    }
    auto sim = Simulation::create(scene);
    std::size_t unknowns = 0;
    for (int k = 0; k < 8; ++k) unknowns = sim->step().unknowns;
    EXPECT_GT(unknowns, 12000u);
    positions[threads - 1] = sim->snapshot().positions;
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(iterations[k][0], iterations[k][1]) << toString(kIterative[k]);
    EXPECT_TRUE(x[k][0] == x[k][1]) << toString(kIterative[k]);
  }
  ASSERT_EQ(positions[0].size(), positions[1].size());
  EXPECT_TRUE(positions[0] == positions[1]);
}
