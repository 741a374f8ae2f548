// The box solids' signed distance (sim/src/SolidBoxes.hpp), which keeps fluid out of tank walls and box
// obstacles: exact values and normals in the cavity, in the walls, at corners, beside open sides and for
// obstacles; and the step's guard, which keeps water on its side of them.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "SolidBoxes.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

/// A 3D tank 1 x 0.5 x 0.8 m, open at the top, walls 0.3 m thick, and a box obstacle inside it.
SolidBoxes<3> openTopTank() {
  Tank tank;
  tank.inner.min = Eigen::Vector3d(0, 0, 0);
  tank.inner.max = Eigen::Vector3d(1.0, 0.5, 0.8);
  tank.open = {Side::Top};
  Box obstacle;
  obstacle.min = Eigen::Vector3d(0.6, 0.1, 0.0);
  obstacle.max = Eigen::Vector3d(0.8, 0.3, 0.2);
  return SolidBoxes<3>(&tank, 0.3, {obstacle});
}

void expectDistance(const SolidBoxes<3>& solids, const Eigen::Vector3d& x, double phi,
                    const Eigen::Vector3d& normal) {
  Eigen::Vector3d n;
  EXPECT_NEAR(solids.distance(x, n), phi, 1e-12) << "at " << x.transpose();
  EXPECT_LT((n - normal).norm(), 1e-12) << "at " << x.transpose() << ": normal " << n.transpose();
}

}  // namespace

TEST(SolidBoxes, CavityDistanceIsToTheNearestClosedFace) {
  const SolidBoxes<3> s = openTopTank();
  expectDistance(s, {0.3, 0.25, 0.05}, 0.05, {0, 0, 1});   // above the floor
  expectDistance(s, {0.02, 0.25, 0.4}, 0.02, {1, 0, 0});   // beside the left wall
  expectDistance(s, {0.3, 0.47, 0.4}, 0.03, {0, -1, 0});   // beside the back wall
  expectDistance(s, {0.3, 0.2, 0.79}, 0.2, {0, 1, 0});     // the open top is no face: the front wall
  expectDistance(s, {0.99, 0.45, 0.3}, 0.01, {-1, 0, 0});  // the nearer of two faces
}

TEST(SolidBoxes, InsideAWallTheNormalPointsToTheNearestSurface) {
  const SolidBoxes<3> s = openTopTank();
  expectDistance(s, {0.3, 0.25, -0.05}, -0.05, {0, 0, 1});   // just through the floor: back up
  expectDistance(s, {0.3, 0.25, -0.25}, -0.05, {0, 0, -1});  // nearer the floor's underside
  expectDistance(s, {-0.1, 0.25, 0.75}, -0.05, {0, 0, 1});   // in the left wall below its rim: over it
  expectDistance(s, {-0.1, 0.25, 0.4}, -0.1, {1, 0, 0});     // in the left wall: back into the tank
}

TEST(SolidBoxes, CornersAndOutsideTheWalls) {
  const SolidBoxes<3> s = openTopTank();
  // Through the floor in a corner: the nearest of the three faces (the floor here).
  expectDistance(s, {0.05, 0.04, -0.01}, -0.01, {0, 0, 1});
  // In the cavity's corner the three faces are the walls' surfaces; the floor the nearest.
  Eigen::Vector3d n;
  EXPECT_NEAR(s.distance({0.04, 0.03, 0.02}, n), 0.02, 1e-12);
  // Above the rim of a side wall, outside the cavity: the distance to the rim's top.
  expectDistance(s, {-0.1, 0.25, 0.9}, 0.1, {0, 0, 1});
  // Beside the tank, outside its walls.
  expectDistance(s, {-0.5, 0.25, 0.4}, 0.2, {-1, 0, 0});
}

TEST(SolidBoxes, ObstaclesAreTheirBoxes) {
  const SolidBoxes<3> s = openTopTank();
  expectDistance(s, {0.55, 0.2, 0.1}, 0.05, {-1, 0, 0});  // in front
  expectDistance(s, {0.79, 0.2, 0.1}, -0.01, {1, 0, 0});  // inside
  expectDistance(s, {0.85, 0.35, 0.1}, std::sqrt(0.005), Eigen::Vector3d(1, 1, 0) / std::sqrt(2.0));  // edge
  // Nearer an obstacle than the floor: the obstacle's.
  expectDistance(s, {0.7, 0.2, 0.24}, 0.04, {0, 0, 1});
}

TEST(SolidBoxes, OpenSidesHaveNoWall) {
  Tank channel;  // 2D, open at the top and the right
  channel.inner.min = Eigen::Vector3d(0, 0, 0);
  channel.inner.max = Eigen::Vector3d(1.0, 0.5, 0);
  channel.open = {Side::Top, Side::Right};
  const SolidBoxes<2> s(&channel, 0.2, {});
  Eigen::Vector2d n;
  // Past the open end: the distance from the floor's end face (a lower bound of the distance to its
  // corner, 0.58 m), not from the floor's plane.
  EXPECT_NEAR(s.distance({1.5, 0.3}, n), 0.5, 1e-12);
  EXPECT_EQ(n, Eigen::Vector2d(1, 0));
  EXPECT_NEAR(s.distance({0.5, 0.3}, n), 0.3, 1e-12);  // above the floor: the open top is no face
  EXPECT_EQ(n, Eigen::Vector2d(0, 1));
  EXPECT_NEAR(s.distance({0.5, -0.05}, n), -0.05, 1e-12);
  EXPECT_EQ(n, Eigen::Vector2d(0, 1));
  EXPECT_FALSE(s.empty());
  EXPECT_TRUE(SolidBoxes<2>(nullptr, 0.0, {}).empty());
  EXPECT_EQ(SolidBoxes<2>(nullptr, 0.0, {}).distance({0.5, 0.5}, n), std::numeric_limits<double>::infinity());
}

// The step's guard (keepOutOfSolids): a 2D column collapses onto a box obstacle, over it and back, at
// Courant 0.5 (the room scenes' step). At every step no fluid particle below the walls' rim is past a
// wall's surface or inside the obstacle. Without the guard a particle went 1.4e-4 m into the obstacle at
// its upper front corner at t = 0.29 s (with outputs every 0.01 s, which cut the steps differently, 0.16
// l0 past the near wall in the run-up; at Courant 0.2, 0.07 l0 into the obstacle): wall particles hold
// water back only through pressure and collisions.
TEST(SolidBoxes, TheStepKeepsWaterOutOfTankWallsAndObstacles) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
    "kernel": {"re_laplacian": 2.1},
    "time": {"end": 0.6, "output_interval": 0.1, "courant": 0.5, "max_dt": 0.01},
    "tank": {"min": [0, 0], "max": [1.0, 1.2], "open": ["top"], "wall_layers": 2, "dummy_layers": 1},
    "fluid": [{"min": [0, 0], "max": [0.2, 0.4]}],
    "obstacles": [{"min": [0.5, 0], "max": [0.6, 0.15]}],
    "domain": {"min": [-1, -1], "max": [2, 3]}
  })",
                                 "collapse_on_obstacle.json");
  auto sim = Simulation::create(scene);
  const std::size_t fluid = sim->particleCount(ParticleType::Fluid);
  float deepest = -1.0f;  // the furthest past a solid's surface, m
  double reach = 0.0;     // the furthest the front came, m
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport&, const Simulation& current) {
    reach = std::max(reach, current.diagnostics().frontX);
    const Snapshot s = current.snapshot();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector3f& x = s.positions[i];
      if (s.types[i] != ParticleType::Fluid || x[1] > 1.2f) continue;  // above the rim the tank is open
      const float intoObstacle = std::min({x[0] - 0.5f, 0.6f - x[0], 0.15f - x[1]});
      deepest = std::max({deepest, -x[0], -x[1], x[0] - 1.0f, intoObstacle});
    }
  };
  const RunSummary run = runSimulation(*sim, scene.endTime, callbacks);
  EXPECT_NEAR(run.simulatedTime, 0.6, 1e-9);
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), fluid);
  std::printf("collapse on an obstacle: deepest past a solid's surface %.2e m\n", deepest);
  EXPECT_LE(deepest, 1e-6f);
  EXPECT_GT(reach, 0.7) << "the water must have come over the obstacle";
}
