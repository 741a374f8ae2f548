#include "mpscave/sim/Run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace mpscave::sim {

RunSummary runSimulation(Simulation& sim, double until, const RunCallbacks& callbacks) {
  const Scene& scene = sim.scene();
  const double end = until >= 0 ? until : scene.endTime;
  const double interval = scene.outputInterval;
  const auto start = std::chrono::steady_clock::now();
  RunSummary summary;
  StepReport last;
  last.time = sim.time();
  std::int64_t outputIndex = 0;
  long long iterationSum = 0;
  if (callbacks.onOutput) callbacks.onOutput(sim, last);
  ++summary.outputs;
  // Next output time, counted in intervals so that rounding does not drift.
  auto nextOutput = [&] { return std::min(end, interval * static_cast<double>(outputIndex + 1)); };
  const double eps = 1e-9 * std::max(1.0, end);
  while (sim.time() < end - eps) {
    last = sim.step(nextOutput() - sim.time());
    ++summary.steps;
    iterationSum += last.solverIterations;
    summary.maxIterations = std::max(summary.maxIterations, last.solverIterations);
    summary.neighbourRebuilds += last.neighbourListRebuilt;
    summary.relistedParticleSteps += last.relisted;
    summary.isolatedParticleSteps += last.isolatedParticles;
    if (callbacks.onStep) callbacks.onStep(last, sim);
    if (sim.time() >= nextOutput() - eps) {
      ++outputIndex;
      if (callbacks.onOutput) callbacks.onOutput(sim, last);
      ++summary.outputs;
    }
    if (callbacks.stop && callbacks.stop() && sim.time() < end - eps) {
      summary.stopped = true;
      break;
    }
  }
  summary.simulatedTime = sim.time();
  summary.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.meanIterations =
      summary.steps ? static_cast<double>(iterationSum) / static_cast<double>(summary.steps) : 0.0;
  return summary;
}

}  // namespace mpscave::sim
