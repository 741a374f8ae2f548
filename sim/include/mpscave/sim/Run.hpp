#pragma once
// The run loop: steps a simulation to an end time, taking outputs at the scene's interval.

#include <cstdint>
#include <functional>

#include "mpscave/sim/Simulation.hpp"

namespace mpscave::sim {

struct RunSummary {
  std::int64_t steps = 0;
  double simulatedTime = 0.0;  ///< s
  double wallSeconds = 0.0;
  std::size_t outputs = 0;
  int maxIterations = 0;
  double meanIterations = 0.0;
  std::size_t neighbourRebuilds = 0;       ///< steps whose lists were all made again after the collisions
  std::size_t relistedParticleSteps = 0;  ///< sum over steps of particles listed again after the collisions
  std::size_t isolatedParticleSteps = 0;  ///< sum over steps of particles set to P = 0 as isolated
  bool stopped = false;                   ///< RunCallbacks::stop ended the run before `until`
};

struct RunCallbacks {
  /// After every step (progress display).
  std::function<void(const StepReport&, const Simulation&)> onStep;
  /// At t = 0 and every output interval (writing files, tests sampling the state).
  std::function<void(const Simulation&, const StepReport&)> onOutput;
  /// Asked after every step (and its output): true ends the run there, with RunSummary::stopped (an
  /// interrupted command: every output delivered before is whole).
  std::function<bool()> stop;
};

/// Steps `sim` until `until` seconds (the scene's end time if negative). Output times are landed on
/// exactly. SimulationFailure propagates after the last good output was delivered.
RunSummary runSimulation(Simulation& sim, double until, const RunCallbacks& callbacks);

}  // namespace mpscave::sim
