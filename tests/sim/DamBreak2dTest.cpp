// Dam break, 2D, against Martin & Moyce (1952), ../shared/data/martin_moyce_1952.csv: surge front
// Z = z/a against T = t sqrt(2 g / a) for T <= 3. Scene: assets/scenes/dam_break_2d.json.
#include <gtest/gtest.h>

#include <cmath>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"
#include "mpscave/sim/Validation.hpp"

using namespace mpscave::sim;

namespace {

/// Runs `scene` (the dam break's geometry) past T = 3 and checks its surge front against the experiment.
void expectFrontFollowsMartinMoyce(const Scene& scene, const char* label) {
  const double a = scene.fluid.at(0).box.max[0] - scene.fluid.at(0).box.min[0];
  const double wall = scene.fluid.at(0).box.min[0];
  const double timeScale = std::sqrt(2.0 * -scene.gravity[1] / a);  // T = t * timeScale
  std::vector<std::pair<double, double>> experiment;
  for (const auto& row : test::readCsvPairs(std::string(MPSCAVE_SHARED_DATA) + "/martin_moyce_1952.csv"))
    if (row.first <= 3.0) experiment.push_back(row);
  ASSERT_GE(experiment.size(), 4u);

  auto sim = Simulation::create(scene);
  const std::size_t fluidCount = sim->particleCount(ParticleType::Fluid);
  std::vector<double> ts{0.0}, zs{1.0};
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport&, const Simulation& s) {
    ts.push_back(s.time() * timeScale);
    zs.push_back((s.diagnostics().frontX - wall) / a);
  };
  runSimulation(*sim, 3.4 / timeScale, callbacks);  // past T = 3, with room for a shift
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), fluidCount);

  const FrontError error = surgeFrontError(ts, zs, experiment);
  const double unshifted = error.unshifted, best = error.shifted, bestShift = error.shift;
  for (const auto& [t, z] : experiment)
    std::printf("  T %.3f  Z_exp %.3f  Z_sim %.3f  Z_sim(T%+.3f) %.3f\n", t, z,
                zs[std::lower_bound(ts.begin(), ts.end(), t) - ts.begin()], bestShift,
                zs[std::lower_bound(ts.begin(), ts.end(), t + bestShift) - ts.begin()]);
  std::printf(
      "dam break 2D, %s: mean |Z_sim/Z_exp - 1| = %.1f %% unshifted, %.1f %% with the fitted shift dT = "
      "%+.3f\n",
      label, 100 * unshifted, 100 * best, bestShift);
  ::testing::Test::RecordProperty("unshifted_error_percent", std::to_string(100 * unshifted));
  ::testing::Test::RecordProperty("shifted_error_percent", std::to_string(100 * best));
  ::testing::Test::RecordProperty("fitted_shift", std::to_string(bestShift));
  // The simulation leads the experiment (its gate release): one fitted shift |dT| <= 0.35 brings it within 5
  // %.
  EXPECT_LE(best, 0.05);
  EXPECT_LE(std::abs(bestShift), 0.35);
  EXPECT_LT(bestShift, 0.0) << "the simulation is expected to lead, not lag, the experiment";
}

}  // namespace

TEST(DamBreak2d, SurgeFrontFollowsMartinMoyce) {
  expectFrontFollowsMartinMoyce(test::shippedScene("dam_break_2d.json"), "walls solved");
}

// The room scenes' wall model (docs/method-as-implemented.md, Walls): the same flow with the walls' pressure mirrored from the
// fluid (measured: 16.3 % unshifted, 1.8 % after dT = -0.28; solved walls 18.0 %, 1.5 %, dT = -0.32).
TEST(DamBreak2d, SurgeFrontFollowsMartinMoyceWithMirroredWalls) {
  Scene scene = test::shippedScene("dam_break_2d.json");
  scene.wallPressure = WallPressure::Mirrored;
  expectFrontFollowsMartinMoyce(scene, "walls mirrored");
}

// Distance walls (sim/src/DistanceWalls.hpp): no solid particle.
TEST(DamBreak2d, SurgeFrontFollowsMartinMoyceWithDistanceWalls) {
  Scene scene = test::shippedScene("dam_break_2d.json");
  scene.walls = WallModel::Distance;
  expectFrontFollowsMartinMoyce(scene, "distance walls");
}
