#include "SimulateCommand.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "Interrupt.hpp"
#include "Progress.hpp"
#include "SceneGeometry.hpp"
#include "SurfaceCommand.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/ParticleOutput.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

namespace mpscave::app {

int runSimulateCommand(const SimulateOptions& options) {
  using namespace mpscave::sim;
  // Everything that can reject the input happens before the output folder exists.
  const Scene scene = loadScene(options.scene);
  std::unique_ptr<tbb::global_control> threads;
  if (options.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(options.threads));
  std::optional<render::SurfaceReconstructor> surfaces;
  if (options.surface)
    surfaces.emplace(surfaceSettingsFor(scene.waterSurface));  // bad settings: before output
  if (surfaces) surfaces->settings().validate(scene.l0);
  auto sim = createSimulation(scene);
  const double end = options.until >= 0 ? options.until : scene.endTime;

  OutputSeries series(options.out);
  Progress progress(end, stderr);
  char header[256];
  std::snprintf(header, sizeof(header),
                "%s: %dD, l0 = %g m, %zu fluid + %zu wall + %zu dummy particles, source %s, %s",
                options.scene.c_str(), scene.dimension, scene.l0, sim->particleCount(ParticleType::Fluid),
                sim->particleCount(ParticleType::Wall), sim->particleCount(ParticleType::Dummy),
                toString(scene.source), toString(scene.solver));
  if (!options.quiet) progress.line(header);

  // Inflows add fluid and outflows remove it: the summary gives the count at the start, the end and the most.
  const std::size_t initialFluid = sim->particleCount(ParticleType::Fluid);
  std::size_t maxFluid = initialFluid;
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport& r, const Simulation& s) {
    maxFluid = std::max(maxFluid, s.particleCount(ParticleType::Fluid));
    if (options.quiet) return;
    char detail[128];
    std::snprintf(detail, sizeof(detail), "dt %.2e s, %d it, res %.1e", r.dt, r.solverIterations,
                  r.solverResidual);
    progress.update(s.time(), static_cast<long long>(s.stepCount()), detail);
  };
  callbacks.stop = interrupted;
  double surfaceMs = 0.0;
  std::size_t surfaceTriangles = 0;
  callbacks.onOutput = [&](const Simulation& s, const StepReport& r) {
    const Snapshot snapshot = s.snapshot();
    if (surfaces) {
      // Before the particles' file, so that an output's files appear together.
      const render::Surface surface = *surfaces->reconstruct(snapshot);
      char name[64];
      std::snprintf(name, sizeof(name), "/surface_%05zu.ply", series.count());
      render::writeMesh(surface.mesh, options.out + name);
      surfaceMs += surface.times.total();
      surfaceTriangles = std::max(surfaceTriangles, surface.mesh.triangleCount());
    }
    series.write(snapshot, s.diagnostics(), r);
  };

  nlohmann::json summary = {{"scene", options.scene},
                            {"dimension", scene.dimension},
                            {"l0", scene.l0},
                            {"initial_fluid_particles", initialFluid},
                            {"wall_particles", sim->particleCount(ParticleType::Wall)},
                            {"dummy_particles", sim->particleCount(ParticleType::Dummy)},
                            {"pressure_source", toString(scene.source)},
                            {"density_estimate", toString(scene.densityEstimate)},
                            {"solver", toString(scene.solver)},
                            {"tolerance", scene.tolerance}};
  int code = 0;
  try {
    const RunSummary r = runSimulation(*sim, end, callbacks);
    summary["status"] = r.stopped ? "interrupted" : "completed";
    if (r.stopped) {
      summary["signal"] = interruptName();
      code = interruptedExitCode();
    }
    summary["steps"] = r.steps;
    summary["simulated_seconds"] = r.simulatedTime;
    summary["wall_seconds"] = r.wallSeconds;
    summary["simulated_seconds_per_wall_second"] = r.wallSeconds > 0 ? r.simulatedTime / r.wallSeconds : 0.0;
    summary["outputs"] = r.outputs;
    summary["mean_solver_iterations"] = r.meanIterations;
    summary["max_solver_iterations"] = r.maxIterations;
    summary["neighbour_list_rebuilds"] = r.neighbourRebuilds;
    summary["relisted_particle_steps"] = r.relistedParticleSteps;
    summary["isolated_particle_steps"] = r.isolatedParticleSteps;
    progress.finish();
    if (!options.quiet) {
      std::ostringstream s;
      s << (r.stopped ? std::string("interrupted by ") + interruptName() +
                            " at t = " + std::to_string(r.simulatedTime) + " s: "
                      : std::string("done: "))
        << r.steps << " steps, " << std::setprecision(3) << r.simulatedTime << " s simulated in "
        << r.wallSeconds << " s, mean " << r.meanIterations << " solver iterations; output in "
        << options.out;
      progress.line(s.str());
    }
  } catch (const SimulationFailure& failure) {
    progress.finish();
    summary["status"] = "failed";
    summary["failure"] = {{"message", failure.what()},
                          {"step", failure.step()},
                          {"particle", failure.particle()},
                          {"quantity", failure.quantity()}};
    summary["outputs"] = series.count();
    std::fprintf(stderr,
                 "error: %s\n(the outputs written before the failure, %zu of them, are intact in %s)\n",
                 failure.what(), series.count(), options.out.c_str());
    code = 4;
  }
  if (surfaces && series.count() > 0)
    summary["surface"] = {{"method", render::toString(surfaces->settings().method)},
                          {"meshes", series.count()},
                          {"mean_ms", surfaceMs / static_cast<double>(series.count())},
                          {"max_triangles", surfaceTriangles}};
  summary["fluid_particles"] = sim->particleCount(ParticleType::Fluid);  // at the end, or at the failure
  summary["max_fluid_particles"] = maxFluid;
  PhaseTimes phases = sim->phaseTimes();
  for (int p = 0; p < PhaseTimes::Count; ++p)
    summary["phase_seconds"][PhaseTimes::name(p)] = phases.seconds[p];
  writeFileAtomically(options.out + "/summary.json", summary.dump(2) + "\n");
  return code;
}

}  // namespace mpscave::app
