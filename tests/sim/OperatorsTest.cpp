// MPS operators on a regular lattice: the gradient of a linear field and the Laplacian of a quadratic
// field match the analytic values inside the lattice (docs/method.md section 3).
#include <gtest/gtest.h>

#include "Lattice.hpp"
#include "mpscave/sim/Particles.hpp"

using namespace mpscave::sim;

template <int Dim>
void checkOperators(double re, double reLap) {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  const double l0 = 0.02;
  test::Lattice<Dim> lattice(Dim == 2 ? 15 : 9, l0, std::max(re, reLap) * l0);
  const auto k = computeKernelConstants<Dim>(l0, re * l0, reLap * l0);
  Vec slope;
  for (int a = 0; a < Dim; ++a) slope[a] = 1.5 - a;
  std::vector<double> linear, quadratic;
  std::vector<Vec> velocity;
  Mat velocityGradient;
  velocityGradient.setZero();
  velocityGradient(0, 0) = 0.3;
  velocityGradient(1, 0) = -0.7;
  velocityGradient(Dim - 1, 1) = 0.2;
  for (const auto& x : lattice.x) {
    linear.push_back(slope.dot(x) + 4.0);
    quadratic.push_back(x.squaredNorm() + slope.dot(x));
    velocity.push_back(velocityGradient * x);
  }
  using Ops = Operators<Dim>;
  const std::size_t i = lattice.centre();
  const auto nb = lattice.lists.of(i);
  EXPECT_NEAR(Ops::numberDensity(i, lattice.x, lattice.type, nb, re * l0), k.n0Gradient, 1e-9);
  const Vec g = Ops::gradient(i, lattice.x, lattice.type, linear, linear[i], nb, re * l0, k.n0Gradient, kAllTypes);
  EXPECT_NEAR((g - slope).norm(), 0.0, 1e-9) << g.transpose();
  // Lap |x|^2 = 2 Dim; the linear part contributes nothing on a symmetric lattice.
  const double lap = Ops::template laplacian<double>(i, lattice.x, lattice.type, quadratic, nb, reLap * l0,
                                                     k.n0Laplacian, k.lambda, kAllTypes);
  EXPECT_NEAR(lap, 2.0 * Dim, 1e-9);
  const Mat G = Ops::velocityGradient(i, lattice.x, velocity, lattice.type, nb, re * l0, k.n0Gradient, kAllTypes);
  EXPECT_NEAR((G - velocityGradient).norm(), 0.0, 1e-9) << G;
  EXPECT_NEAR(Ops::centroidOffset(i, lattice.x, lattice.type, nb, re * l0).norm(), 0.0, 1e-12);
  // A corner particle has a one-sided neighbourhood.
  EXPECT_GT(Ops::centroidOffset(0, lattice.x, lattice.type, lattice.lists.of(0), re * l0).norm(), 0.5 * l0);
}

TEST(Operators, Lattice2D) { checkOperators<2>(2.1, 3.1); }
TEST(Operators, Lattice3D) { checkOperators<3>(2.1, 2.1); }
TEST(Operators, Lattice3DWideLaplacian) { checkOperators<3>(2.1, 3.1); }

TEST(Operators, MinimumPressureGradientIsRepulsive) {
  const double l0 = 0.01;
  test::Lattice<2> lattice(9, l0, 2.1 * l0);
  const auto k = computeKernelConstants<2>(l0, 2.1 * l0, 2.1 * l0);
  std::vector<double> p(lattice.x.size(), 100.0);
  const std::size_t i = lattice.centre();
  p[i] = 50.0;  // a low-pressure particle among uniform neighbours: the plain gradient pulls inward
  using Ops = Operators<2>;
  const auto nb = lattice.lists.of(i);
  const double pMin = Ops::neighbourhoodMinimum(i, lattice.x, lattice.type, p, nb, 2.1 * l0, kAllTypes);
  EXPECT_DOUBLE_EQ(pMin, 50.0);
  // Uniform surroundings: no net force on i either way, by symmetry.
  const auto g = Ops::gradient(i, lattice.x, lattice.type, p, pMin, nb, 2.1 * l0, k.n0Gradient, kAllTypes);
  EXPECT_NEAR(g.norm(), 0.0, 1e-6);
}
