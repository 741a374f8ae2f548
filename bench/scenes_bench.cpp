// mpscave_bench_scenes: for every shipped scene (assets/scenes/*.json), the fluid particle count and how
// fast it runs against real time: simulated seconds per wall second for the simulation alone and with a
// water surface every frame (1/30 s), as `mpscave run` needs. >= 1 means the scene can run live.
//
//   mpscave_bench_scenes [--seconds 0.2] [--threads 2] [--fps 30] [--only NAME]

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "SurfaceCommand.hpp"  // app/: surfaceSettingsFor, the one mapping of /water_surface
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave;
using Clock = std::chrono::steady_clock;

namespace {

/// Simulated seconds per wall second over `seconds` of the scene, with or without a surface per frame.
double factor(const sim::Scene& scene, double seconds, double fps, bool surface, double& surfaceMs) {
  auto simulation = sim::Simulation::create(scene);
  render::SurfaceReconstructor reconstructor(app::surfaceSettingsFor(scene.waterSurface));
  const double until = std::min(seconds, scene.endTime);
  const auto start = Clock::now();
  double next = 0.0, surfaceTotal = 0.0;
  int surfaces = 0;
  while (simulation->time() < until - 1e-12) {
    const double target = std::min(until, next) > simulation->time() + 1e-12 ? std::min(until, next) : until;
    simulation->step(target - simulation->time());
    if (surface && simulation->time() >= next - 1e-12) {
      const auto t0 = Clock::now();
      reconstructor.reconstruct(simulation->snapshot());
      surfaceTotal += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      ++surfaces;
      next += 1.0 / fps;
    } else if (!surface && simulation->time() >= next - 1e-12) {
      next += 1.0 / fps;
    }
  }
  surfaceMs = surfaces ? surfaceTotal / surfaces : 0.0;
  return simulation->time() / std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave_bench_scenes: which shipped scenes run live"};
  double seconds = 0.2, fps = 30.0;
  int threads = 2;
  std::string only;
  app.add_option("--seconds", seconds, "Simulated seconds per scene (from its start)");
  app.add_option("--threads", threads, "Worker threads");
  app.add_option("--fps", fps, "Frames per simulated second (one surface each)");
  app.add_option("--only", only, "One scene (file name without .json)");
  CLI11_PARSE(app, argc, argv);
  tbb::global_control control(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(MPSCAVE_ASSETS) + "/scenes"))
    if (e.path().extension() == ".json" && (only.empty() || e.path().stem() == only)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::printf("%-16s %4s %8s %8s %14s %16s %10s  %s\n", "scene", "dim", "l0 (m)", "fluid", "sim s/wall s",
              "+surface s/wall s", "surface ms", "live?");
  for (const auto& f : files) {
    const sim::Scene scene = sim::loadScene(f.string());
    const std::size_t fluid = sim::Simulation::create(scene)->particleCount(sim::ParticleType::Fluid);
    double surfaceMs = 0.0, ignored = 0.0;
    const double alone = factor(scene, seconds, fps, false, ignored);
    const double withSurface = factor(scene, seconds, fps, true, surfaceMs);
    std::printf("%-16s %4d %8.4g %8zu %14.3f %16.3f %10.1f  %s\n", f.stem().string().c_str(), scene.dimension,
                scene.l0, fluid, alone, withSurface, surfaceMs, withSurface >= 1.0 ? "yes" : "no: bake and play");
    std::fflush(stdout);
  }
  std::printf("(first %.2g simulated s of each scene, %d threads, a surface every 1/%g s; rendering not included)\n",
              seconds, threads, fps);
  return 0;
}
