// Initial particles from a scene: fluid on the l0 lattice, tank walls with their open sides, obstacles
// with wall particles at the surface and dummy particles inside.
#include <gtest/gtest.h>

#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

TEST(ParticleSetup, TankLayersOpenSidesAndObstacles) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
    "time": {"end": 0.1},
    "tank": {"min": [0, 0], "max": [0.2, 0.1], "open": ["top"], "wall_layers": 2, "dummy_layers": 2},
    "obstacles": [{"min": [0.12, 0], "max": [0.2, 0.08]}],
    "fluid": [{"min": [0, 0], "max": [0.1, 0.05], "velocity": [0.5, 0]}]
  })",
                                 "setup.json");
  auto sim = Simulation::create(scene);
  const Snapshot s = sim->snapshot();
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), 10u * 5u);
  int wallAboveTop = 0, obstacleWall = 0, obstacleDummy = 0, tankWall = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f p = s.positions[i];
    if (s.types[i] == ParticleType::Fluid) {
      EXPECT_NEAR(s.velocities[i][0], 0.5f, 1e-6);
      // On the lattice x = (k + 1/2) l0.
      EXPECT_NEAR(std::fmod(p[0] / 0.01f, 1.0f), 0.5f, 1e-3);
      continue;
    }
    if (p[1] > 0.1f) ++wallAboveTop;
    const bool inObstacle = p[0] > 0.12f && p[0] < 0.2f && p[1] > 0.0f && p[1] < 0.08f;
    if (inObstacle) {
      const float depth = std::min({p[0] - 0.12f, 0.2f - p[0], p[1] - 0.0f, 0.08f - p[1]});
      if (s.types[i] == ParticleType::Wall) {
        ++obstacleWall;
        EXPECT_LT(depth, 0.02f + 1e-4f);
      } else {
        ++obstacleDummy;
        EXPECT_GT(depth, 0.02f - 1e-4f);
      }
    } else if (s.types[i] == ParticleType::Wall) {
      ++tankWall;
    }
  }
  EXPECT_EQ(wallAboveTop, 0) << "the open top has no wall";
  EXPECT_GT(obstacleWall, 0);
  EXPECT_GT(obstacleDummy, 0);
  // Left wall: 2 layers x 10 rows, plus the bottom (2 layers under 0..0.12) and the corner block.
  EXPECT_GT(tankWall, 2 * 10 + 2 * 12);
}
