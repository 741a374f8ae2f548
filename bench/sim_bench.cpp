// Simulation speed: ms per step, particle-steps per second and the time per phase, for the 2D and 3D
// dam breaks at several resolutions, with 1 and 2 threads. Prints a table; asserts nothing.
//   mpscave_bench_sim [--threads 1,2] [--steps 100] [--only 2d|3d] [--fluid 4800,22000] [--tolerance 1e-6]
//   [--solver iccg,cholmod] [--walls solved,mirrored,distance]

#include <sys/resource.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "mpscave/sim/NeighbourGrid.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

struct Case {
  std::string scene;
  int dimension;
  double fluidTarget;  // fluid particles wanted
};

double peakMemoryMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

/// l0 giving about `target` fluid particles in the scene's fluid boxes.
double spacingFor(const Scene& s, double target) {
  double volume = 0;
  for (const auto& f : s.fluid) volume += (f.box.max - f.box.min).head(s.dimension).prod();
  return std::pow(volume / target, 1.0 / s.dimension);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave simulation benchmark"};
  std::vector<int> threadCounts{1, 2};
  int steps = 100;
  std::string only;
  double tolerance = 1e-6;
  double warmup = 0.05;
  std::vector<std::string> solvers{"deflated-cg"};
  std::vector<std::string> walls{"solved"};
  app.add_option("--threads", threadCounts, "Thread counts to run")->delimiter(',');
  app.add_option("--steps", steps, "Measured steps per case (3D uses a quarter)");
  app.add_option("--only", only, "2d or 3d");
  std::vector<double> fluidTargets;
  app.add_option("--fluid", fluidTargets,
                 "Fluid particle counts to run instead of the standard sizes (about; e.g. 4800 or 22000)")
      ->delimiter(',');
  app.add_option("--tolerance", tolerance, "Relative tolerance of the pressure solve");
  app.add_option("--warmup", warmup, "Simulated seconds before measuring (the collapse under way)");
  app.add_option("--solver", solvers, "Pressure solvers to compare side by side: deflated-cg, iccg, cholmod")
      ->delimiter(',')
      ->check(CLI::IsMember(solverWords()));
  app.add_option("--walls", walls,
                 "Wall models to compare side by side: solved (the scenes' own), mirrored (docs/method-as-implemented.md, Walls), "
                 "distance (solids as distance fields, no solid particles)")
      ->delimiter(',')
      ->check(CLI::IsMember({"solved", "mirrored", "distance"}));
  std::vector<double> reLaplacians;
  app.add_option("--re-laplacian", reLaplacians,
                 "Laplacian radii in l0 to compare side by side (default: the scenes' own)")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 6.0));
  CLI11_PARSE(app, argc, argv);
  if (reLaplacians.empty()) reLaplacians.push_back(0.0);  // 0: the scene's

  std::vector<Case> cases;
  const std::vector<double> sizes2d =
      fluidTargets.empty() ? std::vector<double>{600, 1600, 4800, 16000} : fluidTargets;
  const std::vector<double> sizes3d =
      fluidTargets.empty() ? std::vector<double>{10000, 22000, 50000} : fluidTargets;
  if (only != "3d")
    for (double n : sizes2d) cases.push_back({"dam_break_2d.json", 2, n});
  if (only != "2d")
    for (double n : sizes3d) cases.push_back({"dam_break_3d.json", 3, n});

  std::printf("%-4s %-11s %-8s %6s %7s %7s %3s %9s %9s %11s %6s |", "dim", "solver", "walls", "re_lap",
              "fluid", "total", "thr", "ms/step", "s/sim-s", "Mpart-st/s", "iters");
  for (int p = 0; p < PhaseTimes::Count; ++p) std::printf(" %9.9s", PhaseTimes::name(p));
  std::printf(" | %9s | %8s\n", "sol.setup", "peak MiB");
  for (const Case& c : cases) {
    for (const std::string& solver : solvers)
      for (const std::string& wallModel : walls)
        for (double reLaplacian : reLaplacians)
          for (int threads : threadCounts) {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                      static_cast<std::size_t>(threads));
            Scene scene = loadScene(std::string(MPSCAVE_ASSETS) + "/scenes/" + c.scene);
            scene.l0 = spacingFor(scene, c.fluidTarget);
            scene.tolerance = tolerance;
            scene.solver = solverKindFromWord(solver);
            scene.wallPressure = wallModel == "mirrored" ? WallPressure::Mirrored : WallPressure::Solved;
            scene.walls = wallModel == "distance" ? WallModel::Distance : WallModel::Particles;
            if (reLaplacian > 0.0) scene.reLaplacian = reLaplacian;
            auto sim = Simulation::create(scene);
            runSimulation(*sim, warmup, {});
            const PhaseTimes before = sim->phaseTimes();
            const int measured = c.dimension == 3 ? std::max(10, steps / 4) : steps;
            long long iterations = 0;
            const double simulatedStart = sim->time();
            const auto start = std::chrono::steady_clock::now();
            for (int k = 0; k < measured; ++k) iterations += sim->step().solverIterations;
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            const double fluid = static_cast<double>(sim->particleCount(ParticleType::Fluid));
            const double simulated = sim->time() - simulatedStart;
            const std::size_t total = sim->particleCount(ParticleType::Fluid) +
                                      sim->particleCount(ParticleType::Wall) +
                                      sim->particleCount(ParticleType::Dummy);
            std::printf("%-4s %-11s %-8s %6.2f %7.0f %7zu %3d %9.3f %9.3f %11.3f %6.1f |",
                        c.dimension == 2 ? "2D" : "3D", solver.c_str(), wallModel.c_str(), scene.reLaplacian,
                        fluid, total, threads, 1e3 * seconds / measured, seconds / simulated,
                        fluid * measured / seconds / 1e6, static_cast<double>(iterations) / measured);
            const PhaseTimes& after = sim->phaseTimes();
            for (int p = 0; p < PhaseTimes::Count; ++p)
              std::printf(" %9.3f", 1e3 * (after.seconds[p] - before.seconds[p]) / measured);
            std::printf(" | %9.3f | %8.1f\n",
                        1e3 * (after.solveSetupSeconds - before.solveSetupSeconds) / measured,
                        peakMemoryMiB());
            std::fflush(stdout);
          }
  }
  std::printf(
      "(ms per phase per step; sol.setup: the part of the solve spent setting up its preconditioner and\n"
      " deflation, or its factorisation; s/sim-s = wall seconds per simulated second; Mpart-st/s = million\n"
      " fluid particle-steps per second; peak\n"
      " memory is the process's so far; tolerance %.0e; measured after %.2f s of simulated collapse;\n"
      " neighbour scan %s)\n",
      tolerance, warmup, neighbourScanDescription());
  return 0;
}
