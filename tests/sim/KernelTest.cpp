// n0 and lambda from the lattice sums (docs/method.md section 3), against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "mpscave/sim/Particles.hpp"

using namespace mpscave::sim;

TEST(Kernel, WeightIsZeroOutsideRadiusAndAtOrigin) {
  EXPECT_DOUBLE_EQ(weight(1.0, 2.1), 1.1);
  EXPECT_DOUBLE_EQ(weight(2.1, 2.1), 0.0);
  EXPECT_DOUBLE_EQ(weight(3.0, 2.1), 0.0);
  EXPECT_DOUBLE_EQ(weight(0.0, 2.1), 0.0);
}

TEST(Kernel, SquareLatticeN0ByHand) {
  // re = 2.1 l0 in 2D: 4 neighbours at 1, 4 at sqrt 2, 4 at 2.
  const double l0 = 0.01;
  const double expected = 4 * (2.1 - 1) + 4 * (2.1 / std::sqrt(2.0) - 1) + 4 * (2.1 / 2 - 1);
  const auto k = computeKernelConstants<2>(l0, 2.1 * l0, 2.1 * l0);
  EXPECT_NEAR(k.n0Gradient, expected, 1e-12);
  EXPECT_NEAR(k.n0Laplacian, expected, 1e-12);
  // lambda = sum r^2 w / sum w, in m^2.
  const double sumR2W =
      l0 * l0 * (4 * 1 * (2.1 - 1) + 4 * 2 * (2.1 / std::sqrt(2.0) - 1) + 4 * 4 * (2.1 / 2 - 1));
  EXPECT_NEAR(k.lambda, sumR2W / expected, 1e-16);
}

TEST(Kernel, CubicLatticeN0ByHand) {
  // re = 2.1 l0 in 3D: 6 at 1, 12 at sqrt 2, 8 at sqrt 3, 6 at 2.
  const double expected =
      6 * (2.1 - 1) + 12 * (2.1 / std::sqrt(2.0) - 1) + 8 * (2.1 / std::sqrt(3.0) - 1) + 6 * (2.1 / 2 - 1);
  const auto k = computeKernelConstants<3>(1.0, 2.1, 2.1);
  EXPECT_NEAR(k.n0Gradient, expected, 1e-12);
}

TEST(Kernel, LaplacianRadiusCountsMoreNeighbours) {
  const auto k = computeKernelConstants<2>(1.0, 2.1, 3.1);
  EXPECT_GT(k.n0Laplacian, k.n0Gradient);
  EXPECT_GT(k.lambda, 1.0);
  EXPECT_LT(k.lambda, 3.1 * 3.1);
}
