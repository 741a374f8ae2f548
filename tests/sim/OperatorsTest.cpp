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
PairStore<Dim> pairsOf(const test::Lattice<Dim>& lattice, std::size_t i, double re, double reLap) {
  PairStore<Dim> out;
  out.resize(static_cast<std::size_t>(lattice.lists.of(i).last - lattice.lists.of(i).first));
  out.resize(Operators<Dim>::collectPairs(i, lattice.x, lattice.lists.of(i), re, reLap, out, 0));
  return out;
}

template <int Dim>
PairRange<Dim> rangeOf(const PairStore<Dim>& v) {
  return {v, 0, v.size()};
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
  EXPECT_NEAR(Ops::numberDensity(lattice.type, nb), k.n0Gradient, 1e-9);
  const Vec g = Ops::gradient(lattice.type, linear, linear[i], nb, k.n0Gradient, kAllTypes);
  EXPECT_NEAR((g - slope).norm(), 0.0, 1e-9) << g.transpose();
  // Lap |x|^2 = 2 Dim; the linear part contributes nothing on a symmetric lattice.
  const double lap =
      Ops::template laplacian<double>(i, lattice.type, quadratic, nb, k.n0Laplacian, k.lambda, kAllTypes);
  EXPECT_NEAR(lap, 2.0 * Dim, 1e-9);
  // Straight from the candidate lists (viscosity's path): the same sum, bit for bit.
  EXPECT_EQ(Ops::template laplacian<double>(i, lattice.type, lattice.x, quadratic, lattice.lists.of(i),
                                            reLap * l0, k.n0Laplacian, k.lambda, kAllTypes),
            lap);
  const Vec viscous =
      Ops::template laplacian<Vec>(i, lattice.type, velocity, nb, k.n0Laplacian, k.lambda, kAllTypes);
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

TEST(Operators, OneWeightColumnServesBothRadiiWhenTheyAreEqual) {
  using Ops = Operators<3>;
  const double l0 = 0.01;
  test::Lattice<3> lattice(7, l0, 2.1 * l0);
  const std::size_t i = lattice.centre();
  const auto two = pairsOf(lattice, i, 2.1 * l0, 2.1 * l0);
  PairStore<3> one;
  one.oneWeight = true;
  one.resize(two.size());
  ASSERT_EQ(Ops::collectPairs(i, lattice.x, lattice.lists.of(i), 2.1 * l0, 2.1 * l0, one, 0), two.size());
  EXPECT_TRUE(one.wLaplacian.empty());
  const auto a = rangeOf(two), b = rangeOf(one);
  for (std::size_t q = 0; q < two.size(); ++q) {
    EXPECT_EQ(a.wLaplacian[q], b.wLaplacian[q]);
    EXPECT_EQ(a.wOverR2[q], two.wGradient[q] / two.r[q].squaredNorm());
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
