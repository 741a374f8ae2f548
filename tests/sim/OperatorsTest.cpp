// MPS operators on a regular lattice: the gradient of a linear field and the Laplacian of a quadratic
// field match the analytic values inside the lattice (docs/method.md section 3). The pairs are collected
// with the same function the simulation uses.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "Lattice.hpp"
#include "mpscave/sim/Particles.hpp"

using namespace mpscave::sim;

namespace {

template <int Dim>
struct Collected {
  PairStore<Dim> store;
  PairCounts counts;
};

template <int Dim>
Collected<Dim> pairsOf(const test::Lattice<Dim>& lattice, std::size_t i, double re, double reLap,
                       bool oneWeight = false) {
  Collected<Dim> c;
  c.store.oneWeight = oneWeight;
  c.store.resize(static_cast<std::size_t>(lattice.lists.of(i).last - lattice.lists.of(i).first));
  c.counts = Operators<Dim>::collectPairs(i, lattice.x, lattice.lists.of(i), re, reLap, c.store, 0);
  return c;
}

template <int Dim>
PairRange<Dim> rangeOf(const Collected<Dim>& c) {
  return {c.store, 0, c.counts.gradient};
}

template <int Dim>
LaplacianPairRange<Dim> laplacianRangeOf(const Collected<Dim>& c) {
  return {c.store, 0, c.counts.laplacian};
}

template <int Dim>
void checkOperators(double re, double reLap) {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  using Ops = Operators<Dim>;
  const double l0 = 0.02;
  test::Lattice<Dim> lattice(Dim == 2 ? 15 : 9, l0, std::max(re, reLap) * l0);
  const auto k = computeKernelConstants<Dim>(l0, re * l0, reLap * l0);
  Vec slope;
  for (int a = 0; a < Dim; ++a) slope[a] = 1.5 - a;
  Mat velocityGradient = Mat::Zero();
  velocityGradient(0, 0) = 0.3;
  velocityGradient(1, 0) = -0.7;
  velocityGradient(Dim - 1, 1) = 0.2;
  std::vector<double> linear, quadratic;
  std::vector<Vec> velocity;
  for (const auto& x : lattice.x) {
    linear.push_back(slope.dot(x) + 4.0);
    quadratic.push_back(x.squaredNorm() + slope.dot(x));
    velocity.push_back(velocityGradient * x);
  }
  const std::size_t i = lattice.centre();
  const auto stored = pairsOf(lattice, i, re * l0, reLap * l0);
  const auto nb = rangeOf(stored);
  const auto wide = laplacianRangeOf(stored);
  EXPECT_NEAR(Ops::numberDensity(lattice.type, nb), k.n0Gradient, 1e-9);
  const Vec g = Ops::gradient(lattice.type, linear, linear[i], nb, k.n0Gradient, kAllTypes);
  EXPECT_NEAR((g - slope).norm(), 0.0, 1e-9) << g.transpose();
  // Lap |x|^2 = 2 Dim; the linear part contributes nothing on a symmetric lattice.
  const double lap =
      Ops::template laplacian<double>(i, lattice.type, quadratic, wide, k.n0Laplacian, k.lambda, kAllTypes);
  EXPECT_NEAR(lap, 2.0 * Dim, 1e-9);
  // Straight from the candidate lists (viscosity's path): the same sum, bit for bit.
  EXPECT_EQ(Ops::template laplacian<double>(i, lattice.type, lattice.x, quadratic, lattice.lists.of(i),
                                            reLap * l0, k.n0Laplacian, k.lambda, kAllTypes),
            lap);
  const Vec viscous =
      Ops::template laplacian<Vec>(i, lattice.type, velocity, wide, k.n0Laplacian, k.lambda, kAllTypes);
  EXPECT_EQ(Ops::template laplacian<Vec>(i, lattice.type, lattice.x, velocity, lattice.lists.of(i),
                                         reLap * l0, k.n0Laplacian, k.lambda, kAllTypes),
            viscous);
  const Mat G = Ops::velocityGradient(i, lattice.type, velocity, nb, k.n0Gradient, kAllTypes);
  EXPECT_NEAR((G - velocityGradient).norm(), 0.0, 1e-9) << G;
  const double divergence = Ops::divergence(i, lattice.type, velocity, nb, k.n0Gradient, kAllTypes);
  EXPECT_NEAR(divergence, velocityGradient.trace(), 1e-9);
  EXPECT_NEAR(divergence, G.trace(), 1e-12);
  EXPECT_NEAR((Ops::correctionMatrix(lattice.type, nb, k.n0Gradient, kAllTypes) - Mat::Identity()).norm(),
              0.0, 1e-9);
  EXPECT_NEAR(Ops::centroidOffset(lattice.type, nb).norm(), 0.0, 1e-12);
  // A corner particle has a one-sided neighbourhood.
  EXPECT_GT(Ops::centroidOffset(lattice.type, rangeOf(pairsOf(lattice, 0, re * l0, reLap * l0))).norm(),
            0.5 * l0);
}

}  // namespace

TEST(Operators, Lattice2D) {
  checkOperators<2>(2.1, 3.1);
}
TEST(Operators, Lattice3D) {
  checkOperators<3>(2.1, 2.1);
}
TEST(Operators, Lattice3DWideLaplacian) {
  checkOperators<3>(2.1, 3.1);
}

TEST(Operators, CorrectedGradientIsExactOnADisorderedNeighbourhood) {
  // Jittered positions: the plain MPS gradient of a linear field is off, the corrected one exact.
  using Ops = Operators<2>;
  const double l0 = 0.01;
  test::Lattice<2> lattice(11, l0, 3.1 * l0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.2 * l0, 0.2 * l0);
  for (auto& x : lattice.x) x += Eigen::Vector2d(jitter(rng), jitter(rng));
  const auto k = computeKernelConstants<2>(l0, 2.1 * l0, 3.1 * l0);
  const Eigen::Vector2d slope(3.0, -9810.0);
  std::vector<double> p;
  for (const auto& x : lattice.x) p.push_back(slope.dot(x));
  const std::size_t i = lattice.centre();
  const auto stored = pairsOf(lattice, i, 2.1 * l0, 3.1 * l0);
  const auto nb = rangeOf(stored);
  const Eigen::Vector2d plain = Ops::gradient(lattice.type, p, p[i], nb, k.n0Gradient, kAllTypes);
  const Eigen::Matrix2d c = Ops::correctionMatrix(lattice.type, nb, k.n0Gradient, kAllTypes);
  const Eigen::Vector2d corrected = c.inverse() * plain;
  EXPECT_GT((plain - slope).norm(), 1e-3 * slope.norm());
  EXPECT_NEAR((corrected - slope).norm(), 0.0, 1e-9 * slope.norm());
  // The simulation's one-pass form gives the same bits.
  const auto fused = Ops::gradientAndCorrection(lattice.type, p, p[i], nb, k.n0Gradient, kAllTypes);
  EXPECT_EQ(fused.gradient, plain);
  EXPECT_EQ(fused.correction, c);
}

TEST(Operators, PairListsHoldEachRadiusInCandidateOrder) {
  // 2D radii 2.1 and 3.1 l0: the gradient list is the pairs within 2.1 l0, the Laplacian list those
  // within 3.1 l0, each in index order; with one radius the Laplacian list is the gradient list.
  const double l0 = 0.01;
  test::Lattice<2> lattice(11, l0, 3.1 * l0);
  const std::size_t i = lattice.centre();
  const auto two = pairsOf(lattice, i, 2.1 * l0, 3.1 * l0);
  std::vector<std::uint32_t> near, wide;
  for (std::uint32_t j : lattice.lists.of(i)) {
    const double d = (lattice.x[j] - lattice.x[i]).norm();
    if (d < 2.1 * l0) near.push_back(j);
    if (d < 3.1 * l0) wide.push_back(j);
  }
  ASSERT_EQ(two.counts.gradient, near.size());
  ASSERT_EQ(two.counts.laplacian, wide.size());
  EXPECT_LT(near.size(), wide.size());
  const auto g = rangeOf(two);
  const auto l = laplacianRangeOf(two);
  for (std::size_t q = 0; q < near.size(); ++q) {
    EXPECT_EQ(g.j[q], near[q]);
    EXPECT_EQ(g.wGradient[q], weight(g.r[q].norm(), 2.1 * l0));
    // w / r^2 from the one division a pair, 1 / r (to the bit).
    const double inverse = 1.0 / g.r[q].norm();
    EXPECT_EQ(g.wOverR2[q], g.wGradient[q] * inverse * inverse);
    EXPECT_NEAR(g.wOverR2[q], g.wGradient[q] / g.r[q].squaredNorm(), 1e-14 * g.wOverR2[q]);
  }
  for (std::size_t q = 0; q < wide.size(); ++q) {
    EXPECT_EQ(l.j[q], wide[q]);
    EXPECT_EQ(l.w[q], weight((lattice.x[wide[q]] - lattice.x[i]).norm(), 3.1 * l0));
  }

  const auto separate = pairsOf(lattice, i, 2.1 * l0, 2.1 * l0);
  const auto one = pairsOf(lattice, i, 2.1 * l0, 2.1 * l0, true);
  EXPECT_TRUE(one.store.wLaplacian.empty());
  ASSERT_EQ(one.counts.laplacian, separate.counts.laplacian);
  const auto a = laplacianRangeOf(separate), b = laplacianRangeOf(one);
  for (std::size_t q = 0; q < a.count; ++q) {
    EXPECT_EQ(a.w[q], b.w[q]);
    EXPECT_EQ(a.j[q], b.j[q]);
  }
}

TEST(Operators, MinimumPressureGradientIsRepulsive) {
  using Ops = Operators<2>;
  const double l0 = 0.01;
  test::Lattice<2> lattice(9, l0, 2.1 * l0);
  const auto k = computeKernelConstants<2>(l0, 2.1 * l0, 2.1 * l0);
  std::vector<double> p(lattice.x.size(), 100.0);
  const std::size_t i = lattice.centre();
  p[i] = 50.0;  // a low-pressure particle among uniform neighbours
  const auto stored = pairsOf(lattice, i, 2.1 * l0, 2.1 * l0);
  const auto nb = rangeOf(stored);
  const double pMin = Ops::neighbourhoodMinimum(i, lattice.type, p, nb, kAllTypes);
  EXPECT_DOUBLE_EQ(pMin, 50.0);
  // Symmetric surroundings: no net force either way.
  EXPECT_NEAR(Ops::gradient(lattice.type, p, pMin, nb, k.n0Gradient, kAllTypes).norm(), 0.0, 1e-6);
  // Displaced towards one neighbour: the force (-gradient) pushes it back, away from the closer side.
  lattice.x[i] += Eigen::Vector2d(0.3 * l0, 0.0);
  const auto moved = pairsOf(lattice, i, 2.1 * l0, 2.1 * l0);
  p[i] = 100.0;
  const double pMin2 = Ops::neighbourhoodMinimum(i, lattice.type, p, rangeOf(moved), kAllTypes);
  EXPECT_DOUBLE_EQ(pMin2, 100.0);
  std::vector<double> raised = p;
  for (auto& v : raised) v += 1.0;
  raised[i] = 100.0;
  const auto g = Ops::gradient(lattice.type, raised, pMin2, rangeOf(moved), k.n0Gradient, kAllTypes);
  EXPECT_GT(g[0], 0.0);  // force -g points to -x, back to the lattice site
}
