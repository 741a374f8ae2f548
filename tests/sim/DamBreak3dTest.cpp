// Dam break, 3D: runs 0.2 s without failure and keeps every particle in the tank. Scene:
// assets/scenes/dam_break_3d.json at a coarser l0 to keep the test short.
#include <gtest/gtest.h>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

void expectRunKeepsEveryParticle(WallModel walls) {
  Scene scene = test::shippedScene("dam_break_3d.json");
  scene.l0 = 0.01;  // 2,000 fluid particles instead of 16,000
  scene.walls = walls;
  auto sim = Simulation::create(scene);
  const std::size_t fluid = sim->particleCount(ParticleType::Fluid);
  EXPECT_EQ(fluid, 10u * 10u * 20u);
  const RunSummary r = runSimulation(*sim, 0.2, {});
  EXPECT_NEAR(r.simulatedTime, 0.2, 1e-9);
  // Every fluid particle finite and inside the tank (its one wall layer and the walls' guard hold it).
  const Snapshot s = sim->snapshot();
  const Eigen::Vector3f lo = scene.tank->inner.min.cast<float>(), hi = scene.tank->inner.max.cast<float>();
  std::size_t inside = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& x = s.positions[i];
    if (s.types[i] == ParticleType::Fluid && x.allFinite() && (x.array() >= lo.array()).all() &&
        (x.array() <= hi.array()).all())
      ++inside;
  }
  EXPECT_EQ(inside, fluid);
  const Diagnostics d = sim->diagnostics();
  EXPECT_GT(d.frontX, scene.fluid[0].box.max[0] + 0.05) << "the column must have collapsed";
  EXPECT_NEAR(d.volume, static_cast<double>(fluid) * std::pow(scene.l0, 3),
              0.03 * fluid * std::pow(scene.l0, 3));
}

}  // namespace

TEST(DamBreak3d, RunsWithoutFailureAndKeepsEveryParticle) {
  expectRunKeepsEveryParticle(WallModel::Particles);
}

// Distance walls (sim/src/DistanceWalls.hpp): no solid particle; the tank's corners and edges hold the water.
TEST(DamBreak3d, RunsWithoutFailureAndKeepsEveryParticleWithDistanceWalls) {
  expectRunKeepsEveryParticle(WallModel::Distance);
}
