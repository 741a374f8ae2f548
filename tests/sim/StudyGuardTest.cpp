// The accuracy study's regression guard (docs/accuracy.md, bench/study.cpp): a small subset of its runs,
// asserting accuracy, not time. The 2D still tank of assets/scenes/hydrostatic_2d.json, 1 s, the bottom
// probe of sim::stillTankProbe; the dam break's guard is DamBreak2d.SurgeFrontFollowsMartinMoyce.

#include <gtest/gtest.h>

#include <cmath>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"
#include "mpscave/sim/Validation.hpp"

using namespace mpscave::sim;

namespace {

constexpr double kNoiseThreshold = 0.05;  // the study's "noisy" line for still tanks, of rho0 g H

ProbeStats stillTank(double l0, PressureSource source, DensityEstimate density, bool oneThreshold = false) {
  Scene scene = test::shippedScene("hydrostatic_2d.json");
  if (oneThreshold) scene.surfaceSeedBeta = scene.surfaceBeta;  // every surface candidate is surface
  scene.l0 = l0;
  scene.source = source;
  scene.densityEstimate = density;
  const Eigen::Vector3d probe = stillTankProbe(scene);
  const double exact = hydrostaticPressure(scene, probe);
  const Box& box = scene.fluid.at(0).box;
  const double rhoGH = scene.rho0 * -scene.gravity[1] * (box.max[1] - box.min[1]);
  auto sim = Simulation::create(scene);
  std::vector<double> t, p;
  double next = 0.0;
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport&, const Simulation& s) {
    if (s.time() < next) return;
    next = s.time() + 1e-3;
    t.push_back(s.time());
    p.push_back(probePressure(s.snapshot(), probe, 2.1 * l0));
  };
  runSimulation(*sim, 1.0, callbacks);
  return probeStats(t, p, exact, 0.3, rhoGH);
}

}  // namespace

TEST(StudyGuard, DefaultMethodStaysOnTheAcceptedSide) {
  // Study: -1.3 % mean bottom error, 2.5 % noise at l0 = 0.0125 (40 layers).
  const ProbeStats s = stillTank(0.0125, PressureSource::Derived, DensityEstimate::NumberDensity);
  std::printf("derived/number-density, l0 = 0.0125: bottom error %+.2f %% (RMS %.2f %%), noise %.2f %%\n",
              100 * s.meanError, 100 * s.rmsError, 100 * s.noise);
  EXPECT_LT(std::abs(s.meanError), 0.03);
  EXPECT_LT(s.noise, kNoiseThreshold) << "the default method became noisy in still water";
}

TEST(StudyGuard, DensitySourceIsAsQuietAsTheDerivedSourceAtRest) {
  // The study's finding (not the expectation it started from): at relaxation 0.3 the density-only source
  // (eq. 34) and the derived source (eq. 37) are equally quiet in still water (2.38 % against 2.52 % at
  // l0 = 0.0125), because div V* vanishes at rest and the two equations coincide.
  const ProbeStats derived = stillTank(0.0125, PressureSource::Derived, DensityEstimate::NumberDensity);
  const ProbeStats density = stillTank(0.0125, PressureSource::Density, DensityEstimate::NumberDensity);
  const double ratio = density.noise / derived.noise;
  std::printf("pressure noise at rest: density %.2f %%, derived %.2f %% (ratio %.2f)\n", 100 * density.noise,
              100 * derived.noise, ratio);
  EXPECT_GT(ratio, 0.75) << "the density source became clearly quieter than the derived source: the study's "
                            "conclusion (docs/accuracy.md) has changed";
  EXPECT_LT(ratio, 1.25) << "the density source became clearly noisier than the derived source: the study's "
                            "conclusion (docs/accuracy.md) has changed";
}

TEST(StudyGuard, EveryMethodIsQuietAtRestOnceGapsInsideTheWaterAreNotSurface) {
  // Study (docs/accuracy.md, 2026-12-15) at l0 = 0.0125: derived 2.4 %, deformation 1.1 %, divergence 0.6 %,
  // mixed 0.4 % of rho0 g H. Before free-surface candidates had to be joined to a seed (/surface/seed_beta),
  // the deformation estimate and the divergence and mixed sources were noisy at rest (13-30 %): their
  // noise was false surface particles inside the water, not the pressure equation. The one-threshold test
  // (seed_beta = beta) brings it back, which is what this test would see if the rule were lost.
  const double l0 = 0.0125;
  const double derived = stillTank(l0, PressureSource::Derived, DensityEstimate::NumberDensity).noise;
  const double deformation = stillTank(l0, PressureSource::Derived, DensityEstimate::Deformation).noise;
  const double divergence = stillTank(l0, PressureSource::Divergence, DensityEstimate::NumberDensity).noise;
  const double mixed = stillTank(l0, PressureSource::Mixed, DensityEstimate::NumberDensity).noise;
  const double oneThreshold =
      stillTank(l0, PressureSource::Divergence, DensityEstimate::NumberDensity, /*oneThreshold=*/true).noise;
  std::printf(
      "noise at rest, l0 = %.4f: derived %.1f %%, deformation %.1f %%, divergence %.1f %%, mixed %.1f %%; "
      "divergence with the one-threshold surface test %.1f %%\n",
      l0, 100 * derived, 100 * deformation, 100 * divergence, 100 * mixed, 100 * oneThreshold);
  EXPECT_LT(derived, kNoiseThreshold);
  EXPECT_LT(deformation, kNoiseThreshold)
      << "the deformation estimate became noisy at rest: docs/accuracy.md changed";
  EXPECT_LT(divergence, kNoiseThreshold)
      << "the divergence source became noisy at rest: docs/accuracy.md changed";
  EXPECT_LT(mixed, kNoiseThreshold) << "the mixed source became noisy at rest: docs/accuracy.md changed";
  EXPECT_GT(oneThreshold, 2.0 * divergence)
      << "the one-threshold surface test no longer makes the divergence source noisy: the reason given in "
         "docs/accuracy.md changed";
}
