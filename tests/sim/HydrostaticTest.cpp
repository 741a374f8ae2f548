// Still water, 2D (docs/method.md section 5): after settling, the bottom pressure matches rho0 g (H - z)
// on average, the pressure over the lower half of the column is accurate in every sampled snapshot, the
// free surface stays put and no particle is lost. Scene: assets/scenes/hydrostatic_2d.json.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

TEST(Hydrostatic, PressureAndSurfaceSettleToTheExactSolution) {
  const Scene scene = test::shippedScene("hydrostatic_2d.json");
  const double l0 = scene.l0, rho0 = scene.rho0, g = -scene.gravity[1];
  const double depth = scene.fluid.at(0).box.max[1] - scene.fluid.at(0).box.min[1];
  const double bottom = scene.fluid.at(0).box.min[1];
  const double width = scene.fluid.at(0).box.max[0] - scene.fluid.at(0).box.min[0];
  const double settle = 0.5;  // s
  auto sim = Simulation::create(scene);
  const std::size_t fluidCount = sim->particleCount(ParticleType::Fluid);

  // Free-surface height: mean over the central columns of the highest particle, plus l0/2.
  auto surfaceHeight = [&](const Snapshot& s) {
    const int columns = static_cast<int>(std::round(width / l0));
    std::map<int, double> top;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.types[i] != ParticleType::Fluid) continue;
      const int c = static_cast<int>(std::floor((s.positions[i][0] - scene.fluid[0].box.min[0]) / l0));
      if (c < columns / 8 || c >= columns - columns / 8) continue;  // away from the wall corners
      auto [it, fresh] = top.emplace(c, s.positions[i][1]);
      if (!fresh) it->second = std::max(it->second, static_cast<double>(s.positions[i][1]));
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
      const double z = s.positions[i][1] - bottom;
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
      if (s.positions[i][0] < tank.min[0] || s.positions[i][0] > tank.max[0] ||
          s.positions[i][1] < tank.min[1] || s.positions[i][1] > tank.max[1])
        ++lost;
    }
    bottomRatioSum += bottomP / bottomExact;
    worstRms = std::max(worstRms, std::sqrt(squared / lower));
    worstSurface = std::max(worstSurface, std::abs(surfaceHeight(s) - depth));
    ++samples;
  };
  runSimulation(*sim, scene.endTime, callbacks);
  ASSERT_GE(samples, 20);
  const double meanBottomError = bottomRatioSum / samples - 1.0;
  RecordProperty("mean_bottom_pressure_error_percent", std::to_string(100 * meanBottomError));
  RecordProperty("worst_snapshot_rms_percent", std::to_string(100 * worstRms));
  RecordProperty("worst_surface_motion_percent_of_H", std::to_string(100 * worstSurface / depth));
  std::printf(
      "still water: mean bottom pressure error %+.2f %%, worst lower-half RMS %.2f %% of rho0 g H, "
      "free surface moved at most %.3f %% of H, over %d snapshots\n",
      100 * meanBottomError, 100 * worstRms, 100 * worstSurface / depth, samples);
  EXPECT_LE(std::abs(meanBottomError), 0.02);
  EXPECT_LE(worstRms, 0.05);
  EXPECT_LE(worstSurface, 0.005 * depth);
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), fluidCount);
}
