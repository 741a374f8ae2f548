// Distance walls (sim/src/DistanceWalls.hpp): a fluid particle resting l0/2 in front of a flat wall gets
// exactly the sums a particle wall (a half-lattice of virtual particles behind the surface) would give it,
// so that with the fluid lattice in front its number density is n0; at a tank's inside corner, the sum of
// the two walls'; beyond the radius, nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "DistanceWalls.hpp"
#include "SolidBoxes.hpp"
#include "mpscave/sim/Particles.hpp"

using namespace mpscave::sim;

namespace {

/// The sums over the lattice sites x0 + l0 k (k integer) for which `solid` holds.
template <int Dim, class Solid>
WallTerms<Dim> latticeSums(const Eigen::Matrix<double, Dim, 1>& x0, double l0, double reG, double reL,
                           Solid solid) {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  WallTerms<Dim> t;
  const int reach = static_cast<int>(std::ceil(std::max(reG, reL) / l0)) + 1;
  int k[3] = {0, 0, 0};
  for (k[0] = -reach; k[0] <= reach; ++k[0])
    for (k[1] = -reach; k[1] <= reach; ++k[1])
      for (k[2] = Dim == 3 ? -reach : 0; k[2] <= (Dim == 3 ? reach : 0); ++k[2]) {
        Vec r;
        for (int a = 0; a < Dim; ++a) r[a] = l0 * k[a];
        if (r.squaredNorm() == 0.0 || !solid(Vec(x0 + r))) continue;
        const double len = r.norm(), wg = weight(len, reG), wl = weight(len, reL);
        t.numberDensity += wg;
        if (len < reG) {
          t.count += 1.0;
          t.sumR += r;
        }
        t.gradient += wg * r / (len * len);
        t.moment += wg * r * r.transpose() / (len * len);
        t.laplacianWeight += wl;
        t.laplacianR += wl * r;
      }
  return t;
}

template <int Dim>
void expectParticleWallSums(double reG, double reL) {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  const double l0 = 0.01;
  Tank tank;
  tank.inner.max = Eigen::Vector3d(0.2, 0.2, 0.2);
  if (Dim == 2) tank.inner.max[2] = 0.0;
  tank.open = {Side::Top};
  const SolidBoxes<Dim> boxes(&tank, 0.1, {});
  const Vec lo = Vec::Zero(), hi = Vec::Constant(0.2);
  const DistanceWalls<Dim> walls([&](const Vec& x, Vec& n) { return boxes.distance(x, n); }, lo, hi,
                                 Vec::Constant(0.5 * l0), l0, reG * l0, reL * l0);
  auto inSolid = [&](const Vec& x) {
    Vec n;
    return boxes.distance(x, n) < 0.0;
  };
  // Resting l0/2 above the floor, away from the side walls.
  Vec x = Vec::Constant(0.105);
  x[Dim - 1] = 0.005;
  const WallTerms<Dim> t = walls.at(x), expected = latticeSums<Dim>(x, l0, reG * l0, reL * l0, inSolid);
  ASSERT_TRUE(t.near);
  EXPECT_NEAR(t.numberDensity, expected.numberDensity, 1e-6 * expected.numberDensity);
  EXPECT_NEAR(t.count, expected.count, 1e-6);
  EXPECT_NEAR(t.laplacianWeight, expected.laplacianWeight, 1e-6 * expected.laplacianWeight);
  EXPECT_LT((t.sumR - expected.sumR).norm(), 1e-6 * expected.sumR.norm());
  EXPECT_LT((t.gradient - expected.gradient).norm(), 1e-6 * expected.gradient.norm());
  EXPECT_LT((t.laplacianR - expected.laplacianR).norm(), 1e-6 * expected.laplacianR.norm());
  EXPECT_LT((t.moment - expected.moment).norm(), 1e-6 * expected.moment.norm());
  // With the fluid lattice in front: n0.
  const KernelConstants k = computeKernelConstants<Dim>(l0, reG * l0, reL * l0);
  const WallTerms<Dim> fluid =
      latticeSums<Dim>(x, l0, reG * l0, reL * l0, [&](const Vec& y) { return !inSolid(y); });
  EXPECT_NEAR(fluid.numberDensity + t.numberDensity, k.n0Gradient, 1e-6 * k.n0Gradient);
  // An inside corner: the floor's and a side wall's.
  Vec corner = x;
  corner[0] = 0.005;
  const WallTerms<Dim> c = walls.at(corner), both = latticeSums<Dim>(corner, l0, reG * l0, reL * l0, inSolid);
  std::printf("%dD corner: number density %.4f (lattice %.4f), count %.2f (%.0f)\n", Dim, c.numberDensity,
              both.numberDensity, c.count, both.count);
  EXPECT_NEAR(c.numberDensity, both.numberDensity, 1e-6 * both.numberDensity);
  EXPECT_NEAR(c.count, both.count, 1e-6 * both.count);
  EXPECT_LT((c.gradient - both.gradient).norm(), 1e-6 * both.gradient.norm());
  EXPECT_LT((c.laplacianR - both.laplacianR).norm(), 1e-6 * both.laplacianR.norm());
  EXPECT_LT((c.moment - both.moment).norm(), 1e-6 * both.moment.norm());
  // Beyond every radius: nothing.
  Vec far = Vec::Constant(0.1);
  EXPECT_FALSE(walls.at(far).near);
}

}  // namespace

TEST(DistanceWalls, AParticleRestingAtAFlatWallSeesAParticleWallsSums2d) {
  expectParticleWallSums<2>(2.1, 3.1);
}
TEST(DistanceWalls, AParticleRestingAtAFlatWallSeesAParticleWallsSums3d) {
  expectParticleWallSums<3>(2.1, 2.1);
}
