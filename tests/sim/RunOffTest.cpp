// Water running off a slope (issue 35): a block of water 0.2 m wide on a 30-degree slope, against the
// tank's left wall, runs down it and across the floor into an outflow. With distance walls nothing may stay
// behind: no particle sticks in the obtuse corner where the slope meets the wall, on the slope, or in the
// floor's corner at its foot, and none gets into the solid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <tuple>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

struct RunOff {
  std::size_t left = 0;     ///< fluid particles left anywhere (the outflow takes what reaches it)
  std::size_t onSlope = 0;  ///< of them, on the slope or in its corners (x < 0.7 m)
  std::size_t past = 0;     ///< fluid particles found inside the slope's solid, over the snapshots
};

RunOff runOff(WallModel walls, WallPressure pressure) {
  Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
    "time": {"end": 2.0, "output_interval": 0.05, "courant": 0.2, "max_dt": 0.002},
    "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0], "max": [1.2, 2.0], "open": ["top"]},
    "fluid": [{"min": [0, 0.3], "max": [0.2, 0.6]}],
    "outflow": [{"min": [0.8, 0], "max": [1.2, 0.3]}]
  })",
                           "run_off.json");
  scene.walls = walls;
  scene.wallPressure = pressure;
  // The slope: solid below the line from (0, 0.4) falling at 30 degrees to the floor at x = 0.69 m.
  const double theta = 30.0 * M_PI / 180.0;
  const Eigen::Vector3d normal(std::sin(theta), std::cos(theta), 0.0);  // into the water
  const Eigen::Vector3d top(0.0, 0.4, 0.0);
  const SolidShape slope = test::halfPlaneSolid(scene, normal, top);
  auto sim = Simulation::create(scene, {slope});
  RunOff r;
  RunCallbacks callbacks;
  callbacks.onOutput = [&](const Simulation& current, const StepReport&) {
    const Snapshot s = current.snapshot();
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.types[i] == ParticleType::Fluid && slope.distance(s.positions[i].cast<double>()) < -1e-6)
        ++r.past;
  };
  runSimulation(*sim, scene.endTime, callbacks);
  const Snapshot s = sim->snapshot();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.types[i] != ParticleType::Fluid) continue;
    ++r.left;
    if (s.positions[i].x() < 0.7f) ++r.onSlope;
  }
  return r;
}

}  // namespace

// Measured at 2 s: distance walls leave nothing (all gone by 1.5 s); solved and mirrored particle walls
// leave 5 particles each, 3 of them on the slope (resting there at 0.01 m/s), printed for comparison.
TEST(RunOff, NoParticleStaysOnASlopeOrInItsCornersWithDistanceWalls) {
  for (const auto& [walls, pressure, label] :
       {std::tuple{WallModel::Distance, WallPressure::Solved, "distance walls"},
        std::tuple{WallModel::Particles, WallPressure::Solved, "solved particle walls"},
        std::tuple{WallModel::Particles, WallPressure::Mirrored, "mirrored particle walls"}}) {
    const RunOff r = runOff(walls, pressure);
    std::printf("%s: %zu fluid particles left at 2 s, %zu of them on the slope; %zu found inside it\n", label,
                r.left, r.onSlope, r.past);
    if (walls != WallModel::Distance) continue;  // for comparison
    EXPECT_EQ(r.onSlope, 0u);
    EXPECT_EQ(r.left, 0u);
    EXPECT_EQ(r.past, 0u);
  }
}
