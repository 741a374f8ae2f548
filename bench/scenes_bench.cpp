// mpscave_bench_scenes: for every shipped scene (assets/scenes/*.json), the fluid particle count and how
// fast it runs against real time: simulated seconds per wall second for the simulation alone and with a
// water surface every frame (1/30 s), as `mpscave run` needs. >= 1 means the scene can run live. Then
// as `mpscave run` runs live, with a thread of its own making the surfaces (the newest snapshot when it
// is free), the two threads sharing the cores: the simulation's factor and how many frames were meshed.
//
// The window measured is [T, T + seconds], the scene first run to T unmeasured: T = --from, or by default
// 0 for scenes without inflows and, for scenes with inflows (they fill up), the window that ends when the
// last inflow stops, when they hold the most water. The table gives the fluid particles at both ends.
//
//   mpscave_bench_scenes [--seconds 0.2] [--from T] [--threads 2] [--fps 30] [--only NAME]
//   [--walls particles,distance] [--l0 0.08]

#include <tbb/global_control.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include "SceneGeometry.hpp"   // app/: the scene's meshes as solids
#include "SurfaceCommand.hpp"  // app/: surfaceSettingsFor, the one mapping of /water_surface
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/NeighbourGrid.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave;
using Clock = std::chrono::steady_clock;

namespace {

struct Window {
  double from = 0.0, until = 0.0;
  std::size_t fluidFrom = 0, fluidUntil = 0;
};

/// One run over the window.
struct Measured {
  double factor = 0.0;                ///< simulated seconds per wall second
  long frames = 0;                    ///< frame times passed (snapshots published)
  long surfaces = 0;                  ///< surfaces made
  long steps = 0;                     ///< steps taken in the window
  double msPerStep = 0.0;             ///< wall ms per step
  double surfaceMs = 0.0;             ///< mean ms per surface, when made
  render::SurfaceTimes surfaceSplit;  ///< mean ms per surface in each stage
  double snapshotMs = 0.0;            ///< mean ms per snapshot taken for a surface (in surfaceMs)
  double relisted = 0.0;              ///< particles listed again after the collisions / all particles, summed
  std::array<double, sim::PhaseTimes::Count> phaseMs{};  ///< wall ms per step in each phase
};

/// The scene's simulation run to `from` (unmeasured).
std::unique_ptr<sim::Simulation> simulatedTo(const sim::Scene& scene, const app::SceneGeometry& geometry,
                                             double from) {
  auto simulation = app::createSimulation(scene, geometry);
  while (simulation->time() < from - 1e-12) simulation->step(from - simulation->time());
  return simulation;
}

/// The window run with or without a surface per frame.
Measured measure(const sim::Scene& scene, const app::SceneGeometry& geometry, Window& w, double fps,
                 bool surface) {
  auto simulation = simulatedTo(scene, geometry, w.from);
  w.fluidFrom = simulation->particleCount(sim::ParticleType::Fluid);
  render::SurfaceReconstructor reconstructor(app::surfaceSettingsFor(scene.waterSurface));
  const sim::PhaseTimes before = simulation->phaseTimes();
  const double until = w.until;
  const auto start = Clock::now();
  double next = w.from, surfaceTotal = 0.0;
  int surfaces = 0;
  Measured m;
  while (simulation->time() < until - 1e-12) {
    // As `mpscave run` steps live: at the stable step, not cut to land on the frame times; a surface of
    // the first state at or after each frame time.
    const std::size_t particles = simulation->particleCount(sim::ParticleType::Fluid) +
                                  simulation->particleCount(sim::ParticleType::Wall) +
                                  simulation->particleCount(sim::ParticleType::Dummy);
    m.relisted += static_cast<double>(simulation->step(until - simulation->time()).relisted) /
                  static_cast<double>(std::max<std::size_t>(1, particles));
    ++m.steps;
    if (simulation->time() < next - 1e-12) continue;
    if (surface) {
      const auto t0 = Clock::now();
      const sim::Snapshot snapshot = simulation->fluidSnapshot();
      m.snapshotMs += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      const render::SurfaceTimes t = reconstructor.reconstruct(snapshot)->times;
      surfaceTotal += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      m.surfaceSplit.rasterise += t.rasterise;
      m.surfaceSplit.filter += t.filter;
      m.surfaceSplit.mesh += t.mesh;
      ++surfaces;
    }
    ++m.frames;
    next = (std::floor(simulation->time() * fps + 1e-9) + 1.0) / fps;
  }
  m.surfaceMs = surfaces ? surfaceTotal / surfaces : 0.0;
  m.surfaces = surfaces;
  for (double* stage :
       {&m.surfaceSplit.rasterise, &m.surfaceSplit.filter, &m.surfaceSplit.mesh, &m.snapshotMs})
    *stage = surfaces ? *stage / surfaces : 0.0;
  w.fluidUntil = simulation->particleCount(sim::ParticleType::Fluid);
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  m.msPerStep = m.steps ? 1e3 * wall / static_cast<double>(m.steps) : 0.0;
  for (int p = 0; p < sim::PhaseTimes::Count; ++p)
    m.phaseMs[p] = m.steps ? 1e3 * (simulation->phaseTimes().seconds[p] - before.seconds[p]) /
                                 static_cast<double>(m.steps)
                           : 0.0;
  m.factor = (simulation->time() - w.from) / wall;
  return m;
}

/// The window run as `mpscave run` runs live (app/RunCommand.cpp), but not paced to the wall clock: this
/// thread steps and publishes a snapshot of the first state at or after each frame time, a surface
/// thread meshes the newest one when it is free (the snapshots it is too slow for are skipped), the two
/// sharing the cores. The factor is the simulation's; `surfaces` of `frames` were meshed.
Measured measureThreaded(const sim::Scene& scene, const app::SceneGeometry& geometry, const Window& w,
                         double fps) {
  auto simulation = simulatedTo(scene, geometry, w.from);
  render::SurfaceReconstructor reconstructor(app::surfaceSettingsFor(scene.waterSurface));
  std::mutex mutex;
  std::condition_variable published;
  std::shared_ptr<const sim::Snapshot> latest;
  long frames = 0, surfaces = 0;
  bool done = false;
  double surfaceTotal = 0.0;
  std::thread surfaceThread([&] {
    long seen = 0;
    while (true) {
      std::shared_ptr<const sim::Snapshot> snapshot;
      {
        std::unique_lock<std::mutex> lock(mutex);
        published.wait(lock, [&] { return done || frames > seen; });
        if (frames == seen) break;
        seen = frames;
        snapshot = latest;
      }
      const auto t0 = Clock::now();
      reconstructor.reconstruct(*snapshot);
      std::lock_guard<std::mutex> lock(mutex);
      surfaceTotal += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      ++surfaces;
    }
  });
  Measured m;
  const auto start = Clock::now();
  double next = w.from;
  while (simulation->time() < w.until - 1e-12) {
    simulation->step(w.until - simulation->time());
    ++m.steps;
    if (simulation->time() < next - 1e-12) continue;
    auto snapshot = std::make_shared<const sim::Snapshot>(simulation->fluidSnapshot());
    {
      std::lock_guard<std::mutex> lock(mutex);
      latest = std::move(snapshot);
      ++frames;
    }
    published.notify_one();
    next = (std::floor(simulation->time() * fps + 1e-9) + 1.0) / fps;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  {
    std::lock_guard<std::mutex> lock(mutex);
    done = true;
  }
  published.notify_one();
  surfaceThread.join();
  m.factor = (simulation->time() - w.from) / wall;
  m.msPerStep = m.steps ? 1e3 * wall / static_cast<double>(m.steps) : 0.0;
  m.frames = frames;
  m.surfaces = surfaces;
  m.surfaceMs = surfaces ? surfaceTotal / static_cast<double>(surfaces) : 0.0;
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave_bench_scenes: which shipped scenes run live"};
  double seconds = 0.2, fps = 30.0, from = -1.0;
  int threads = 2;
  std::string only;
  app.add_option("--seconds", seconds, "Simulated seconds per scene (from its start)");
  app.add_option("--from", from,
                 "Start of the measured window, simulated s (clipped to end - seconds); default: 0, or the "
                 "end of the last inflow minus --seconds");
  app.add_option("--threads", threads, "Worker threads");
  app.add_option("--fps", fps, "Frames per simulated second (one surface each)");
  app.add_option("--only", only, "One scene (file name without .json)");
  std::vector<std::string> solvers;
  app.add_option("--solver", solvers,
                 "Pressure solvers to run each scene with, one after the other (default: the scene's own)")
      ->delimiter(',')
      ->check(CLI::IsMember(sim::solverWords()));
  std::vector<std::string> walls;
  app.add_option("--walls", walls,
                 "Wall models to run each scene with, one after the other: particles, distance (default: the "
                 "scene's own)")
      ->delimiter(',')
      ->check(CLI::IsMember({"particles", "distance"}));
  double l0 = 0.0;
  app.add_option("--l0", l0, "Particle spacing instead of the scene's (m)")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (solvers.empty()) solvers.emplace_back();
  if (walls.empty()) walls.emplace_back();
  tbb::global_control control(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(MPSCAVE_ASSETS) + "/scenes"))
    if (e.path().extension() == ".json" && (only.empty() || e.path().stem() == only))
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  struct Split {
    std::string name;          ///< scene and solver
    Measured alone, surfaced;  ///< the simulation alone (its phases) and with a surface (its stages)
  };
  std::vector<Split> splits;
  std::printf("%-16s %-11s %4s %8s %13s %14s %12s %8s %14s %17s %10s %16s %12s  %s\n", "scene", "solver",
              "dim", "l0 (m)", "window (s)", "fluid", "steps/sim s", "ms/step", "sim s/wall s",
              "+surface s/wall s", "surface ms", "threads s/wall s", "surfaces", "live?");
  for (const auto& f : files)
    for (const std::string& solver : solvers)
      for (const std::string& wall : walls) {
        sim::Scene scene = sim::loadScene(f.string());
        if (!solver.empty()) scene.solver = sim::solverKindFromWord(solver);
        if (!wall.empty())
          scene.walls = wall == "distance" ? sim::WallModel::Distance : sim::WallModel::Particles;
        if (l0 > 0.0) scene.l0 = l0;
        const app::SceneGeometry geometry = app::loadSceneGeometry(scene);
        double start = from;
        if (start < 0) {
          start = 0.0;
          for (const auto& in : scene.inflows)
            start = std::max(start, std::min(in.end, scene.endTime) - seconds);
        }
        Window w;
        w.until = std::min(scene.endTime, start + seconds);
        w.from = std::max(0.0, w.until - seconds);
        const Measured alone = measure(scene, geometry, w, fps, false);
        const Measured withSurface = measure(scene, geometry, w, fps, true);
        const Measured threaded = measureThreaded(scene, geometry, w, fps);
        const std::string window =
            std::to_string(w.from).substr(0, 4) + "-" + std::to_string(w.until).substr(0, 4);
        const std::string fluid = w.fluidFrom == w.fluidUntil
                                      ? std::to_string(w.fluidFrom)
                                      : std::to_string(w.fluidFrom) + "-" + std::to_string(w.fluidUntil);
        const std::string meshed = std::to_string(threaded.surfaces) + "/" + std::to_string(threaded.frames);
        const std::string label =
            f.stem().string() + (scene.walls == sim::WallModel::Distance ? "/dist" : "");
        std::printf("%-16s %-11s %4d %8.4g %13s %14s %12.0f %8.2f %14.3f %17.3f %10.1f %16.3f %12s  %s\n",
                    label.c_str(), sim::toString(scene.solver), scene.dimension, scene.l0, window.c_str(),
                    fluid.c_str(), static_cast<double>(alone.steps) / (w.until - w.from), alone.msPerStep,
                    alone.factor, withSurface.factor, withSurface.surfaceMs, threaded.factor, meshed.c_str(),
                    withSurface.factor >= 1.0 ? "yes" : "no: bake and play");
        std::fflush(stdout);
        splits.push_back({label + " " + sim::toString(scene.solver), alone, withSurface});
      }
  // Where a step's time goes (the simulation alone) and a surface's (ms per surface by stage): what to
  // speed up for a scene that is not live.
  std::printf("\n%-28s %8s %8s |", "ms per step, by phase", "ms/step", "relisted");
  for (int p = 0; p < sim::PhaseTimes::Count; ++p) std::printf(" %14.14s", sim::PhaseTimes::name(p));
  std::printf(" %14s | %9s %9s %9s %9s\n", "other", "snapshot", "rasterise", "filter", "mesh");
  for (const Split& split : splits) {
    const Measured& m = split.alone;
    const Measured& s = split.surfaced;
    std::printf("%-28s %8.2f %7.1f%% |", split.name.c_str(), m.msPerStep,
                m.steps ? 100.0 * m.relisted / static_cast<double>(m.steps) : 0.0);
    double phases = 0.0;
    for (double ms : m.phaseMs) {
      std::printf(" %14.2f", ms);
      phases += ms;
    }
    std::printf(" %14.2f | %9.2f %9.2f %9.2f %9.2f\n", m.msPerStep - phases, s.snapshotMs,
                s.surfaceSplit.rasterise, s.surfaceSplit.filter, s.surfaceSplit.mesh);
  }
  std::printf(
      "(%.2g simulated s of each scene, %d threads, a surface every 1/%g s; rendering not included; "
      "neighbour scan %s)\n",
      seconds, threads, fps, sim::neighbourScanDescription());
  return 0;
}
