// Still water, 2D (docs/method.md section 5): after settling, the bottom pressure matches rho0 g (H - z)
// on average, the pressure over the lower half of the column is accurate in every sampled snapshot, the
// free surface stays put and no particle is lost. Scene: assets/scenes/hydrostatic_2d.json.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

/// Bounds on still water's errors, as fractions of rho0 g H (pressure) and of H (the surface's motion).
struct StillWaterBounds {
  double bottom = 0.02, rms = 0.05, surface = 0.005;
};

/// Still water, 2D or 3D (up is the last axis): after `settle` s, the mean bottom pressure error, the worst
/// snapshot's RMS over the lower half and the free surface's largest motion, over the scene's run, within
/// `bounds`. Every fluid particle must stay inside the tank's cavity.
void expectStillWater(const Scene& scene, const char* label, StillWaterBounds bounds, double settle = 0.5) {
  const int dim = scene.dimension, up = dim - 1;
  const double l0 = scene.l0, rho0 = scene.rho0, g = -scene.gravity[up];
  const Box& water = scene.fluid.at(0).box;
  const double depth = water.max[up] - water.min[up];
  const double bottom = water.min[up];
  auto sim = Simulation::create(scene);
  const std::size_t fluidCount = sim->particleCount(ParticleType::Fluid);

  // Free-surface height: mean over the central columns (of l0 across, away from the walls' corners) of
  // the highest particle, plus l0/2.
  auto surfaceHeight = [&](const Snapshot& s) {
    std::map<std::pair<int, int>, double> top;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.types[i] != ParticleType::Fluid) continue;
      int c[2] = {0, 0};
      bool central = true;
      for (int a = 0; a < up; ++a) {
        const int columns = static_cast<int>(std::round((water.max[a] - water.min[a]) / l0));
        c[a] = static_cast<int>(std::floor((s.positions[i][a] - water.min[a]) / l0));
        central = central && c[a] >= columns / 8 && c[a] < columns - columns / 8;
      }
      if (!central) continue;
      auto [it, fresh] = top.emplace(std::make_pair(c[0], c[1]), s.positions[i][up]);
      if (!fresh) it->second = std::max(it->second, static_cast<double>(s.positions[i][up]));
    }
    double sum = 0;
    for (const auto& [c, y] : top) sum += y;
    return sum / static_cast<double>(top.size()) + 0.5 * l0 - bottom;
  };

  double bottomRatioSum = 0.0, worstRms = 0.0, worstSurface = 0.0;
  int samples = 0;
  std::size_t lost = 0;
  RunCallbacks callbacks;
  callbacks.onOutput = [&](const Simulation& current, const StepReport&) {
    if (current.time() < settle) return;
    const Snapshot s = current.snapshot();
    const auto& p = s.fields.at("pressure");
    double bottomP = 0, bottomExact = 0, squared = 0;
    int lower = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.types[i] != ParticleType::Fluid) continue;
      const double z = s.positions[i][up] - bottom;
      const double exact = rho0 * g * (depth - z);
      if (z < l0) {
        bottomP += p[i];
        bottomExact += exact;
      }
      if (z < 0.5 * depth) {
        squared += std::pow((p[i] - exact) / (rho0 * g * depth), 2);
        ++lower;
      }
      const auto& tank = scene.tank->inner;
      // On the face itself is inside (the guard puts a particle there; the snapshot's floats round it).
      constexpr double kFace = 1e-6;  // m
      for (int a = 0; a < dim; ++a)
        if (s.positions[i][a] < tank.min[a] - kFace || (a != up && s.positions[i][a] > tank.max[a] + kFace)) {
          if (!lost)
            std::printf("past the wall at t = %.3f s: axis %d at %.6g m\n", current.time(), a,
                        s.positions[i][a]);
          ++lost;
          break;
        }
    }
    bottomRatioSum += bottomP / bottomExact;
    worstRms = std::max(worstRms, std::sqrt(squared / lower));
    worstSurface = std::max(worstSurface, std::abs(surfaceHeight(s) - depth));
    ++samples;
  };
  runSimulation(*sim, scene.endTime, callbacks);
  ASSERT_GE(samples, 10);
  const double meanBottomError = bottomRatioSum / samples - 1.0;
  ::testing::Test::RecordProperty("mean_bottom_pressure_error_percent",
                                  std::to_string(100 * meanBottomError));
  ::testing::Test::RecordProperty("worst_snapshot_rms_percent", std::to_string(100 * worstRms));
  ::testing::Test::RecordProperty("worst_surface_motion_percent_of_H",
                                  std::to_string(100 * worstSurface / depth));
  std::printf(
      "still water %dD, %s: mean bottom pressure error %+.2f %%, worst lower-half RMS %.2f %% of rho0 g H, "
      "free surface moved at most %.3f %% of H, over %d snapshots\n",
      dim, label, 100 * meanBottomError, 100 * worstRms, 100 * worstSurface / depth, samples);
  EXPECT_LE(std::abs(meanBottomError), bounds.bottom);
  EXPECT_LE(worstRms, bounds.rms);
  EXPECT_LE(worstSurface, bounds.surface * depth);
  EXPECT_EQ(lost, 0u) << "fluid particles past the walls' surface";
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), fluidCount);
}

}  // namespace

TEST(Hydrostatic, PressureAndSurfaceSettleToTheExactSolution) {
  expectStillWater(test::shippedScene("hydrostatic_2d.json"), "particle walls (solved)", {});
}

// Distance walls (sim/src/DistanceWalls.hpp): no solid particle, and the bottom pressure within 1 %
// (measured: -0.5 %, worst RMS 4.3 %, the surface within 0.33 % of H; solved particle walls -0.6 %, 4.2 %,
// 0.39 %).
TEST(Hydrostatic, DistanceWallsSettleToTheExactSolutionWithoutSolidParticles) {
  Scene scene = test::shippedScene("hydrostatic_2d.json");
  scene.walls = WallModel::Distance;
  auto sim = Simulation::create(scene);
  EXPECT_EQ(sim->particleCount(ParticleType::Wall) + sim->particleCount(ParticleType::Dummy), 0u);
  expectStillWater(scene, "distance walls", {0.01, 0.05, 0.005});
}

// The same in 3D, a column 0.16 x 0.16 m across and 0.5 m deep at l0 = 0.01 m (50 layers, as in 2D), after
// the same 0.5 s of settling. Measured over 1 s: -0.48 % at the bottom, a worst lower-half RMS of 5.95 %
// (the first snapshots after settling; later ones 2-4 %), the surface within 0.43 % of H (0.59 % over 2 s);
// solved particle walls in the same column: -2.54 %, 4.49 %, 1.45 %; mirrored ones: -2.02 %, 8.81 %,
// 1.21 %. At 20 layers (l0 = 0.02 m, 0.3 m across) all three are noisier (distance walls 15.6 % RMS,
// solved 7.3 %, mirrored 9.7 %): the pressure noise of the number-density source grows as (l0/dt)^2 at
// the same step, and a narrow column (0.1 m, ten particles across) is noisiest with distance walls
// (46 % RMS against solved walls' 5.4 %): its fluid slides along the smooth walls' vertical edges, where
// a particle wall's lattice holds it.
TEST(Hydrostatic, DistanceWallsIn3dSettleToTheExactSolutionWithoutSolidParticles) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.01, "walls": "distance",
    "time": {"end": 1.0, "output_interval": 0.025, "courant": 0.2, "max_dt": 0.002},
    "kernel": {"re_gradient": 2.1, "re_laplacian": 2.1},
    "tank": {"min": [0, 0, 0], "max": [0.16, 0.16, 0.6], "open": ["top"]},
    "fluid": [{"min": [0, 0, 0], "max": [0.16, 0.16, 0.5]}]
  })",
                                 "still_water_3d_distance.json");
  auto sim = Simulation::create(scene);
  EXPECT_EQ(sim->particleCount(ParticleType::Wall) + sim->particleCount(ParticleType::Dummy), 0u);
  expectStillWater(scene, "distance walls", {0.01, 0.07, 0.006});
}

namespace {

/// Over the still-water scene's run from 0.3 to 1 s at the Laplacian radius 2.1 l0 (the scene's; set here
/// so that the test keeps its subject), with `seedBeta`, at every step: the fluid particles flagged surface
/// more than 3 l0 below the water line, summed, and the worst lower-half RMS pressure error (of rho0 g H).
struct DeepSurface {
  long flagged = 0;
  double worstRms = 0.0;
};

DeepSurface deepSurfaceParticles(double seedBeta) {
  Scene scene = test::shippedScene("hydrostatic_2d.json");
  scene.surfaceSeedBeta = seedBeta;
  scene.reLaplacian = 2.1;
  const double l0 = scene.l0, rhoG = scene.rho0 * -scene.gravity[1];
  const double bottom = scene.fluid.at(0).box.min[1];
  const double depth = scene.fluid.at(0).box.max[1] - bottom;
  auto sim = Simulation::create(scene);
  DeepSurface r;
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport&, const Simulation& current) {
    if (current.time() < 0.3) return;
    const Snapshot s = current.snapshot();
    const auto& surface = s.fields.at("surface");
    const auto& p = s.fields.at("pressure");
    double squared = 0.0;
    int lower = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.types[i] != ParticleType::Fluid) continue;
      const double z = s.positions[i][1] - bottom;
      if (surface[i] > 0.5f && z < depth - 3.0 * l0) ++r.flagged;
      if (z < 0.5 * depth) {
        squared += std::pow((p[i] - rhoG * (depth - z)) / (rhoG * depth), 2);
        ++lower;
      }
    }
    r.worstRms = std::max(r.worstRms, std::sqrt(squared / lower));
  };
  runSimulation(*sim, 1.0, callbacks);
  return r;
}

}  // namespace

// A gap inside the water makes free-surface candidates (n < beta n0 with a one-sided neighbourhood): one
// or a few particles beside it, with n from 0.94 to 0.97 n0. Joined to no seed (n < seed_beta n0) through
// other candidates, they stay in the pressure system. With every candidate taken as surface (seed_beta =
// beta, the one-threshold test) they took P = 0 and pulled the column's pressure down for a step
// (measured at the Laplacian radius 2.1 l0: a worst snapshot of 43.5 % RMS).
TEST(Hydrostatic, GapsInsideTheWaterAreNotFreeSurface) {
  const Scene scene = test::shippedScene("hydrostatic_2d.json");
  const DeepSurface joined = deepSurfaceParticles(scene.surfaceSeedBeta);
  const DeepSurface every = deepSurfaceParticles(scene.surfaceBeta);
  std::printf(
      "deep particles flagged surface over the steps from 0.3 to 1 s: %ld (seed_beta %.2f), %ld "
      "(seed_beta = beta); worst RMS %.1f %%, %.1f %%\n",
      joined.flagged, scene.surfaceSeedBeta, every.flagged, 100 * joined.worstRms, 100 * every.worstRms);
  EXPECT_EQ(joined.flagged, 0);
  EXPECT_GT(every.flagged, 0)
      << "no gap inside the water made a candidate: this test no longer tests the rule";
  // Every step from 0.3 s on, the settling included, is judged here (the still-water test judges its 31
  // snapshots after 0.5 s against 5 %): the false surface particles make the worst of them.
  EXPECT_LT(joined.worstRms, 0.5 * every.worstRms);
}

namespace {

/// Mean pressure of the bottom fluid layer (z < l0) from 0.5 s on, the fluid particles past the first
/// wall layer at any output, the deepest one past the walls' surface, and whether the run completed: still
/// water 0.5 m deep in a 1.5 x 1.5 m tank at the room scenes' resolution (l0 = 0.1 m, Laplacian radius 2.1
/// l0, nu = 0), with the walls' pressure `walls` ("solved" or "mirrored").
struct StillWater3d {
  double bottomPressure = 0.0;
  std::size_t outside = 0;
  float deepest = -1.0f;  ///< the furthest a fluid particle came past the walls' surface, m
  float highest = 0.0f;   ///< the highest a fluid particle came from 0.5 s on, m
  double bottomHeight = 0.0;   ///< mean height of the bottom fluid layer from 0.5 s on, m
  double floorPressure = 0.0;  ///< mean output pressure of the floor's first wall layer (z = -0.05 m), Pa
  bool completed = false;
};

StillWater3d stillWater3d(int wallLayers, int dummyLayers, double maxDt,
                          const std::string& walls = "solved") {
  const std::string text = R"({
    "format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.1, "nu": 0,
    "time": {"end": 1.5, "output_interval": 0.1, "courant": 0.2, "max_dt": )" +
                           std::to_string(maxDt) + R"(},
    "pressure": {"tolerance": 1e-4, "walls": ")" +
                           walls + R"("},
    "kernel": {"re_gradient": 2.1, "re_laplacian": 2.1},
    "tank": {"min": [0, 0, 0], "max": [1.5, 1.5, 1.0], "open": ["top"], "wall_layers": )" +
                           std::to_string(wallLayers) + R"(, "dummy_layers": )" +
                           std::to_string(dummyLayers) +
                           R"(},
    "fluid": [{"min": [0, 0, 0], "max": [1.5, 1.5, 0.5]}]
  })";
  const Scene scene = parseScene(text, "still_water_3d.json");
  auto sim = Simulation::create(scene);
  StillWater3d r;
  double sum = 0.0, heightSum = 0.0, floorSum = 0.0;
  int samples = 0;
  RunCallbacks callbacks;
  callbacks.onOutput = [&](const Simulation& current, const StepReport&) {
    const Snapshot s = current.snapshot();
    const auto& p = s.fields.at("pressure");
    double bottom = 0.0, height = 0.0, floor = 0.0;
    int count = 0, floorCount = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector3f& xi = s.positions[i];
      if (s.types[i] == ParticleType::Wall && xi[2] < 0.0f && xi[2] > -0.1f && xi[0] > 0.2f && xi[0] < 1.3f &&
          xi[1] > 0.2f && xi[1] < 1.3f) {
        floor += p[i];
        ++floorCount;
      }
      if (s.types[i] != ParticleType::Fluid) continue;
      const Eigen::Vector3f x = s.positions[i];
      // Past the first wall layer's centres (l0/2 behind the walls' surface).
      if ((x.array() < -0.05f).any() || x[0] > 1.55f || x[1] > 1.55f) ++r.outside;
      r.deepest = std::max({r.deepest, -x[0], -x[1], -x[2], x[0] - 1.5f, x[1] - 1.5f});
      if (x[2] < 0.1f) {
        bottom += p[i];
        height += x[2];
        ++count;
      }
    }
    if (current.time() >= 0.5 - 1e-9)
      for (std::size_t i = 0; i < s.size(); ++i)
        if (s.types[i] == ParticleType::Fluid) r.highest = std::max(r.highest, s.positions[i][2]);
    if (current.time() >= 0.5 - 1e-9 && count > 0) {
      sum += bottom / count;
      heightSum += height / count;
      floorSum += floorCount ? floor / floorCount : 0.0;
      ++samples;
    }
  };
  try {
    runSimulation(*sim, scene.endTime, callbacks);
    r.completed = true;
  } catch (const SimulationFailure&) {
  }
  r.bottomPressure = samples ? sum / samples : 0.0;
  r.bottomHeight = samples ? heightSum / samples : 0.0;
  r.floorPressure = samples ? floorSum / samples : 0.0;
  return r;
}

}  // namespace

// Walls of one layer (the second a dummy, as flood_room's meshes have): with the Laplacian radius at
// 2.1 l0 the second layer's weight in the first fluid layer's equations is at most 0.05-0.2 of a
// neighbour's, so the bottom pressure is that of two wall layers (measured 3,990 against 3,974 Pa). At
// the largest step the room scenes take at rest (0.02 s) the four corner particles of either tank drift
// into the corners and down (solved walls hold the water through its compression, which grows with the
// step: docs/method-as-implemented.md, Walls); the solids' guard (keepOutOfSolids) holds them on the floor's surface.
// Without it, with one wall layer they came 0.019 m past it (3,920 Pa at the bottom), and with two wall
// layers and one dummy layer they sank through the floor and the run failed at 0.5 s.
TEST(Hydrostatic, OneWallLayerIn3dGivesTheBottomPressureOfTwoAndBothHoldTheWaterAtTheLargestStep) {
  const StillWater3d two = stillWater3d(2, 1, 0.01);
  const StillWater3d one = stillWater3d(1, 2, 0.01);
  const StillWater3d oneLargeStep = stillWater3d(1, 2, 0.02);
  const StillWater3d twoLargeStep = stillWater3d(2, 1, 0.02);
  ASSERT_TRUE(two.completed && one.completed && oneLargeStep.completed && twoLargeStep.completed);
  std::printf(
      "3D still water, bottom layer pressure: two wall layers %.0f Pa (%.0f Pa at 0.02 s), one %.0f Pa (%.0f "
      "Pa at 0.02 s); deepest past the walls' surface %.3f, %.3f, %.3f, %.3f m; the bottom layer sunk below "
      "its lattice height (0.05 m) by %.4f, %.4f, %.4f, %.4f m\n",
      two.bottomPressure, twoLargeStep.bottomPressure, one.bottomPressure, oneLargeStep.bottomPressure,
      two.deepest, twoLargeStep.deepest, one.deepest, oneLargeStep.deepest, 0.05 - two.bottomHeight,
      0.05 - twoLargeStep.bottomHeight, 0.05 - one.bottomHeight, 0.05 - oneLargeStep.bottomHeight);
  EXPECT_NEAR(one.bottomPressure / two.bottomPressure, 1.0, 0.015);
  EXPECT_NEAR(oneLargeStep.bottomPressure / two.bottomPressure, 1.0, 0.015);
  EXPECT_NEAR(twoLargeStep.bottomPressure / two.bottomPressure, 1.0, 0.015);
  // The compression that carries the water's weight (docs/method-as-implemented.md, Walls): at the still-water tests' step the
  // bottom layer sits within 0.1 l0 of its lattice height (measured 0.006 m below it with either wall).
  EXPECT_LT(std::max(0.05 - one.bottomHeight, 0.05 - two.bottomHeight), 0.01);
  EXPECT_EQ(two.outside + one.outside + oneLargeStep.outside + twoLargeStep.outside, 0u);
  // No particle past the walls' surface (the guard's margin for tanks).
  EXPECT_LE(std::max({two.deepest, one.deepest, oneLargeStep.deepest, twoLargeStep.deepest}), 1e-6f);
}

// Mirrored walls (the room scenes' model, docs/method-as-implemented.md, Walls) with one wall and one dummy layer, as the rooms
// have them: the bottom pressure of solved walls (measured 3,911 and 3,956 Pa against 3,974), and the water
// stays inside the first wall layer at the largest step. Before the mirrored pressure was held at zero
// above the water (the hydrostatic extrapolation gave the dry walls there a suction), the water crept up
// the tank's walls and corners (43 particles above the surface's layer by 1.5 s).
TEST(Hydrostatic, MirroredWallsGiveTheBottomPressureOfSolvedWallsAndHoldTheWater) {
  const StillWater3d solved = stillWater3d(2, 1, 0.01);
  const StillWater3d mirrored = stillWater3d(1, 1, 0.01, "mirrored");
  const StillWater3d mirroredLargeStep = stillWater3d(1, 1, 0.02, "mirrored");
  ASSERT_TRUE(solved.completed && mirrored.completed && mirroredLargeStep.completed);
  // The floor's wall layer: the bottom layer's pressure carried down to its centres (z = -0.05 m).
  const double floorExpected = mirrored.bottomPressure + 1000 * 9.81 * (mirrored.bottomHeight + 0.05);
  std::printf(
      "3D still water, bottom layer pressure: solved walls %.0f Pa, mirrored %.0f Pa (%.0f Pa at 0.02 s); "
      "deepest past the walls' surface %.3f, %.3f m; highest above the still surface %.3f, %.3f m; the "
      "floor's wall layer shows %.0f Pa (hydrostatic below the bottom layer: %.0f Pa; solved walls %.0f "
      "Pa); the bottom layer sunk below its lattice height (0.05 m) by %.4f m, %.4f m at 0.02 s\n",
      solved.bottomPressure, mirrored.bottomPressure, mirroredLargeStep.bottomPressure, mirrored.deepest,
      mirroredLargeStep.deepest, mirrored.highest, mirroredLargeStep.highest, mirrored.floorPressure,
      floorExpected, solved.floorPressure, 0.05 - mirrored.bottomHeight,
      0.05 - mirroredLargeStep.bottomHeight);
  EXPECT_NEAR(mirrored.bottomPressure / solved.bottomPressure, 1.0, 0.02);
  EXPECT_NEAR(mirroredLargeStep.bottomPressure / solved.bottomPressure, 1.0, 0.02);
  // Mirrored walls carry the weight without a compression: the bottom layer within 0.05 l0 of its lattice
  // height at either step (measured 0.001 and 0.003 m above it).
  EXPECT_LT(std::abs(0.05 - mirrored.bottomHeight), 0.005);
  EXPECT_LT(std::abs(0.05 - mirroredLargeStep.bottomHeight), 0.005);
  EXPECT_EQ(mirrored.outside + mirroredLargeStep.outside, 0u);
  // No particle climbs a layer above the surface (the top layer's centres are at 0.45 m).
  EXPECT_LT(std::max(mirrored.highest, mirroredLargeStep.highest), 0.5f);
  // The walls' output pressure (what the fluid gives them) continues the water's hydrostatic pressure.
  EXPECT_NEAR(mirrored.floorPressure / floorExpected, 1.0, 0.02);
}

namespace {

/// Still water 0.5 m deep in a 2D tank whose right side is a wall inclined at `degrees` to the floor, meeting
/// it at x = 0.3 m (the acute corner in the water), as a solid shape (a half-plane) with distance walls: the
/// bottom layer's pressure from 0.5 to 3 s, averaged in time, at each lattice column of the floor left of
/// the corner, as a fraction of rho0 g (H - y); the worst column's error and the corner's.
struct InclinedWall {
  double worst = 0.0, corner = 0.0;
  int columns = 0;
  std::size_t past = 0;  ///< fluid particles found past the inclined wall's surface, over the snapshots
};

InclinedWall stillWaterAtAnInclinedWall(double degrees) {
  Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01, "walls": "distance",
    "time": {"end": 3.0, "output_interval": 0.05, "courant": 0.2, "max_dt": 0.002},
    "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0], "max": [1.4, 0.6], "open": ["top"]},
    "fluid": [{"min": [0, 0], "max": [1.4, 0.5]}]
  })",
                           "inclined_wall.json");
  const double theta = degrees * M_PI / 180.0, x0 = 0.3, l0 = scene.l0, depth = 0.5;
  const double rhoG = scene.rho0 * -scene.gravity[1];
  const Eigen::Vector3d normal(-std::sin(theta), std::cos(theta), 0.0);  // into the water
  const SolidShape slope = test::halfPlaneSolid(scene, normal, Eigen::Vector3d(x0, 0, 0));
  auto sim = Simulation::create(scene, {slope});
  const int columns = static_cast<int>(std::round(x0 / l0));
  std::vector<double> ratio(static_cast<std::size_t>(columns), 0.0);
  std::vector<int> samples(static_cast<std::size_t>(columns), 0);
  InclinedWall r;
  RunCallbacks callbacks;
  callbacks.onOutput = [&](const Simulation& current, const StepReport&) {
    const Snapshot s = current.snapshot();
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.types[i] == ParticleType::Fluid && slope.distance(s.positions[i].cast<double>()) < -1e-6)
        ++r.past;
    if (current.time() < 0.5 - 1e-9) return;
    const auto& p = s.fields.at("pressure");
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double x = s.positions[i][0], y = s.positions[i][1];
      if (s.types[i] != ParticleType::Fluid || y >= l0 || x >= x0) continue;
      const auto c = static_cast<std::size_t>(std::floor(x / l0));
      ratio[c] += p[i] / (rhoG * (depth - y));
      ++samples[c];
    }
  };
  runSimulation(*sim, scene.endTime, callbacks);
  for (int c = 0; c < columns; ++c) {
    if (!samples[static_cast<std::size_t>(c)]) continue;
    const double error = ratio[static_cast<std::size_t>(c)] / samples[static_cast<std::size_t>(c)] - 1.0;
    r.worst = std::max(r.worst, std::abs(error));
    r.corner = error;  // the last column with water: the one at the corner
    ++r.columns;
  }
  return r;
}

}  // namespace

// The issue's bound: 2 % along the whole floor, the acute corner included (a published polygon-wall MPS
// model misses the 30-degree corner by 11 %, an improved one by 1.3 %). Measured: worst columns 1.4, 1.8
// and 1.8 %, the corners +0.6, -1.3 and -1.7 %; the error is the floor's as a whole (about -1.5 %, the
// P = 0 surface's half-layer offset at 50 layers), not the corner's.
TEST(Hydrostatic, DistanceWallsHoldTheBottomPressureAtInclinedWalls) {
  for (double degrees : {30.0, 45.0, 60.0}) {
    const InclinedWall r = stillWaterAtAnInclinedWall(degrees);
    std::printf(
        "inclined wall %.0f deg: bottom pressure worst column %.2f %%, the corner's %+.2f %% (%d columns)\n",
        degrees, 100 * r.worst, 100 * r.corner, r.columns);
    EXPECT_EQ(r.columns, 30) << degrees << " degrees: water on every column of the floor";
    EXPECT_LE(r.worst, 0.02) << degrees << " degrees";
    EXPECT_EQ(r.past, 0u) << degrees << " degrees: fluid past the inclined wall";
  }
}
