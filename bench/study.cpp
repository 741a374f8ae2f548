// mpscave_study: accuracy against cost, and stability where methods fail (docs/accuracy.md).
//
// Runs the validation cases (2D dam break against Martin & Moyce 1952, 2D and 3D still tanks, a 3D dam
// break) across resolution, pressure source, intermediate density, solver and tolerance, and time step;
// records errors and cost per run into one CSV (runs.csv), the still tank's bottom pressure over time
// per method (series/), and resumes: runs already in runs.csv are not run again.
//
//   mpscave_study [--out study] [--jobs 2] [--quick] [--only CASE] [--list] [--max-wall 300]
//
// Every run is single-threaded (its own TBB arena of one thread); --jobs runs go side by side.

#include <CLI/CLI.hpp>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"
#include "mpscave/sim/Validation.hpp"

using namespace mpscave::sim;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// A run is "noisy" when its probe's high-frequency RMS (highFrequencyRms, 0.05 s window) exceeds this
// fraction of rho0 g H: 5 % in the still tanks (2 l0 above the floor); 50 % at the dam break's back-wall
// foot, where every method's pressure spikes at 25-40 % (docs/accuracy.md).
constexpr double kNoiseStill = 0.05;
constexpr double kNoiseDamBreak = 0.5;

const char* kStill3d = R"({
  "format": "mpscave-scene", "version": 1,
  "description": "Still water, 3D: 0.3 m deep in a 0.2 x 0.2 m tank (the study's 3D still tank).",
  "dimension": 3, "l0": 0.025, "rho0": 1000, "nu": 1e-6, "gravity": [0, 0, -9.81],
  "time": {"end": 1.0, "output_interval": 0.1, "step": "adaptive", "courant": 0.2, "max_dt": 0.002},
  "pressure": {"source": "derived", "density": "number-density", "solver": "iccg", "tolerance": 1e-6},
  "kernel": {"re_gradient": 2.1, "re_laplacian": 2.1},
  "tank": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.35], "open": ["top"], "wall_layers": 2, "dummy_layers": 2},
  "fluid": [{"min": [0, 0, 0], "max": [0.2, 0.2, 0.3]}]
})";

struct Case {
  std::string name;
  bool damBreak = false;
  double until = 0.0;   ///< s simulated
  double settle = 0.0;  ///< still tanks: errors from this time on
  std::vector<double> spacings;
  Scene base;
};

struct RunSpec {
  std::string caseName;
  double l0 = 0.0;
  PressureSource source = PressureSource::Derived;
  DensityEstimate density = DensityEstimate::NumberDensity;
  SolverKind solver = SolverKind::Iccg;
  double tolerance = 1e-6;
  double courant = 0.2;    ///< adaptive steps
  double fixedDt = 0.0;    ///< > 0: fixed steps of this size
  double relaxation = 0.3;  ///< weight of the density deviation (derived and density sources)
  bool series = false;     ///< write the probe's time series
  std::string walls = "solved";  ///< solved or mirrored wall particles, or distance walls
  std::string sweep;

  std::string key() const {
    std::ostringstream s;
    s << caseName << "|l0=" << l0 << "|" << sourceWord() << "|" << densityWord() << "|"
      << toString(solver) << "|tol=" << tolerance << "|"
      << (fixedDt > 0 ? "dt=" + std::to_string(fixedDt) : "C=" + std::to_string(courant));
    if (relaxation != 0.3) s << "|relax=" << relaxation;
    if (walls != "solved") s << "|walls=" << walls;
    return s.str();
  }
  const char* sourceWord() const {
    switch (source) {
      case PressureSource::Derived: return "derived";
      case PressureSource::Density: return "density";
      case PressureSource::Divergence: return "divergence";
      case PressureSource::Mixed: return "mixed";
    }
    return "?";
  }
  const char* densityWord() const { return density == DensityEstimate::NumberDensity ? "number-density" : "deformation"; }
  std::string method() const { return std::string(sourceWord()) + "/" + densityWord(); }
};

struct Result {
  std::string status = "stable";  ///< stable, noisy, failed
  std::string failure;            ///< blow-up, penetration, volume loss, solver, timeout
  std::string detail;
  double simulated = 0.0, wall = 0.0;
  std::int64_t steps = 0;
  std::size_t particles = 0, fluid = 0;
  double meanIterations = 0.0;
  double frontUnshifted = NAN, frontShifted = NAN, frontShift = NAN;
  double bottomMeanError = NAN, bottomRmsError = NAN;
  double noise = NAN;
  double volumeDrift = NAN;
  std::size_t lost = 0;  ///< fluid particles found inside or behind the walls at the end
};

std::vector<Case> makeCases(const std::string& assets, bool quick) {
  std::vector<Case> cases;
  Case d2{"dam_break_2d", true, 0.30, 0.0, {0.008, 0.005, 0.004, 0.003}, loadScene(assets + "/scenes/dam_break_2d.json")};
  Case s2{"still_2d", false, 1.0, 0.3, {0.02, 0.0125, 0.01, 0.0083}, loadScene(assets + "/scenes/hydrostatic_2d.json")};
  Case s3{"still_3d", false, 1.0, 0.3, {0.04, 0.033, 0.025, 0.02}, parseScene(kStill3d, "still_3d (bench/study.cpp)")};
  Case d3{"dam_break_3d", true, 0.25, 0.0, {0.0125, 0.01, 0.008, 0.00667}, loadScene(assets + "/scenes/dam_break_3d.json")};
  if (quick) {
    d2.spacings = {0.008, 0.005};
    s2.spacings = {0.02, 0.0125};
    return {d2, s2};
  }
  return {d2, s2, s3, d3};
}

double defaultSpacing(const std::string& c) {
  if (c == "dam_break_2d") return 0.004;
  if (c == "still_2d") return 0.01;
  if (c == "still_3d") return 0.025;
  return 0.01;
}

/// The case's coarsest spacing (quick plans stay cheap).
double byNameSpacing(const std::string& name, const std::vector<Case>& cases) {
  for (const auto& c : cases)
    if (c.name == name) return c.spacings.front();
  return defaultSpacing(name);
}

std::vector<RunSpec> makePlan(const std::vector<Case>& cases, bool quick) {
  const std::vector<PressureSource> sources = quick ? std::vector<PressureSource>{PressureSource::Derived, PressureSource::Density, PressureSource::Mixed}
                                                    : std::vector<PressureSource>{PressureSource::Derived, PressureSource::Density, PressureSource::Divergence, PressureSource::Mixed};
  const std::vector<DensityEstimate> densities = quick ? std::vector<DensityEstimate>{DensityEstimate::NumberDensity}
                                                       : std::vector<DensityEstimate>{DensityEstimate::NumberDensity, DensityEstimate::Deformation};
  std::vector<RunSpec> plan;
  std::set<std::string> seen;
  auto add = [&](RunSpec r) {
    if (seen.insert(r.key()).second) plan.push_back(r);
  };
  // 1. Method x resolution, default solver and step.
  for (const auto& c : cases)
    for (double l0 : c.spacings)
      for (auto s : sources)
        for (auto d : densities) {
          RunSpec r;
          r.caseName = c.name;
          r.l0 = l0;
          r.source = s;
          r.density = d;
          r.series = c.name == "still_2d" && std::abs(l0 - 0.01) < 1e-9;
          r.sweep = "resolution";
          add(r);
        }
  // 2. Solver and tolerance (2D cases, default resolution, derived and density sources).
  for (const char* c : {"dam_break_2d", "still_2d"}) {
    if (quick && std::string(c) == "still_2d") continue;
    for (auto s : {PressureSource::Derived, PressureSource::Density})
      for (double tol : quick ? std::vector<double>{1e-2, 1e-8} : std::vector<double>{1e-2, 1e-4, 1e-6, 1e-8})
        for (auto solver : {SolverKind::Iccg, SolverKind::Cholmod}) {
          if (solver == SolverKind::Cholmod && tol != 1e-6) continue;  // direct: one run
          RunSpec r;
          r.caseName = c;
          r.l0 = defaultSpacing(c);
          r.source = s;
          r.solver = solver;
          r.tolerance = tol;
          r.sweep = "solver";
          add(r);
        }
  }
  // 2b. Relaxation of the density deviation: 1 is Koshizuka & Oka's original density source.
  for (const char* c : {"dam_break_2d", "still_2d"})
    for (auto s : {PressureSource::Derived, PressureSource::Density})
      for (double relax : {0.1, 0.3, 0.5, 0.7, 1.0}) {
        RunSpec r;
        r.caseName = c;
        r.l0 = quick ? byNameSpacing(c, cases) : defaultSpacing(c);
        r.source = s;
        r.relaxation = relax;
        r.series = std::string(c) == "still_2d" && !quick;
        r.sweep = "relaxation";
        add(r);
      }
  // 3. Time step: Courant numbers for the dam break, fixed steps beyond the stable limit for both.
  for (const auto& c : cases) {
    if (c.name != "dam_break_2d" && c.name != "still_2d") continue;
    const std::vector<double> spacings = quick ? std::vector<double>{c.spacings.front()}
                                               : std::vector<double>{c.spacings.front(), defaultSpacing(c.name)};
    for (double l0 : spacings)
      for (auto s : sources)
        for (auto d : densities) {
          std::vector<std::pair<double, double>> steps;  // (courant, fixed dt)
          if (c.damBreak) {
            for (double C : quick ? std::vector<double>{0.1, 0.8} : std::vector<double>{0.1, 0.2, 0.4, 0.8}) steps.emplace_back(C, 0.0);
            for (double dt : quick ? std::vector<double>{0.004} : std::vector<double>{0.002, 0.004}) steps.emplace_back(0.0, dt);
          } else {
            for (double dt : quick ? std::vector<double>{0.002, 0.008} : std::vector<double>{0.002, 0.004, 0.008, 0.016}) steps.emplace_back(0.0, dt);
          }
          for (const auto& [C, dt] : steps) {
            RunSpec r;
            r.caseName = c.name;
            r.l0 = l0;
            r.source = s;
            r.density = d;
            r.courant = C > 0 ? C : 0.2;
            r.fixedDt = dt;
            r.sweep = "step";
            add(r);
          }
        }
  }
  // 4. Wall model: solved and mirrored wall particles and distance walls (no solid particles), every case
  // and resolution, the default method.
  for (const auto& c : cases)
    for (double l0 : c.spacings)
      for (const char* walls : {"solved", "mirrored", "distance"}) {
        RunSpec r;
        r.caseName = c.name;
        r.l0 = l0;
        r.walls = walls;
        r.sweep = "walls";
        add(r);
      }
  return plan;
}

struct StopRun {};

/// The speed a "left the domain" failure names ("...; speed 21991.3 m/s"), 0 when none.
double speedIn(const std::string& message) {
  const auto at = message.rfind("speed ");
  return at == std::string::npos ? 0.0 : std::atof(message.c_str() + at + 6);
}  // thrown from the step callback when a run exceeds its wall-time budget

Result runOne(const Case& c, const RunSpec& spec, const std::string& shared, const fs::path& seriesDir, double maxWall) {
  Result out;
  Scene scene = c.base;
  scene.l0 = spec.l0;
  scene.source = spec.source;
  scene.densityEstimate = spec.density;
  scene.solver = spec.solver;
  scene.tolerance = spec.tolerance;
  scene.courant = spec.courant;
  scene.relaxation = spec.relaxation;
  scene.walls = spec.walls == "distance" ? WallModel::Distance : WallModel::Particles;
  if (spec.walls == "mirrored") scene.wallPressure = WallPressure::Mirrored;
  if (spec.walls == "solved") scene.wallPressure = WallPressure::Solved;
  if (spec.fixedDt > 0) {
    scene.stepMode = TimeStepMode::Fixed;
    scene.fixedDt = spec.fixedDt;
  }
  const int up = scene.dimension - 1;
  const double g = -scene.gravity[up];
  const Box fluidBox = scene.fluid.at(0).box;
  const double a = fluidBox.max[0] - fluidBox.min[0];
  const double height = fluidBox.max[up] - fluidBox.min[up];
  const double rhoGH = scene.rho0 * g * height;
  const double timeScale = std::sqrt(2.0 * g / a);

  std::unique_ptr<Simulation> sim;
  try {
    sim = Simulation::create(scene);
  } catch (const std::exception& e) {
    out.status = "failed";
    out.failure = "setup";
    out.detail = e.what();
    return out;
  }
  out.fluid = sim->particleCount(ParticleType::Fluid);
  out.particles = out.fluid + sim->particleCount(ParticleType::Wall) + sim->particleCount(ParticleType::Dummy);
  const double volume0 = sim->diagnostics().volume;

  // Probe: still tanks 2 l0 above the floor at the centre (sim::stillTankProbe); dam breaks at the back
  // wall's foot.
  Eigen::Vector3d probe = stillTankProbe(scene);
  if (c.damBreak) probe[0] = fluidBox.min[0] + 1.5 * spec.l0;
  const double exact = hydrostaticPressure(scene, probe);

  std::vector<double> T{0.0}, Z{1.0}, pt, pv;
  double iterations = 0.0, maxSpeed = 0.0, nextProbe = 0.0;
  const auto start = Clock::now();
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport& r, const Simulation& s) {
    iterations += r.solverIterations;
    const Diagnostics d = s.diagnostics();
    maxSpeed = std::max(maxSpeed, d.maxSpeed);
    if (c.damBreak) {
      T.push_back(s.time() * timeScale);
      Z.push_back((d.frontX - fluidBox.min[0]) / a);
    }
    if (s.time() >= nextProbe) {  // every millisecond
      nextProbe = s.time() + 1e-3;
      const double p = probePressure(s.snapshot(), probe, 2.1 * spec.l0);
      if (std::isfinite(p)) {
        pt.push_back(s.time());
        pv.push_back(p);
      }
    }
    if (std::chrono::duration<double>(Clock::now() - start).count() > maxWall) throw StopRun{};
  };
  try {
    runSimulation(*sim, c.until, callbacks);
  } catch (const SimulationFailure& f) {
    out.status = "failed";
    const std::string what = f.what();
    out.failure = what.find("did not converge") != std::string::npos ? "solver"
                  : what.find("not finite") != std::string::npos   ? "blow-up"
                  : what.find("left the domain") != std::string::npos
                      ? (std::max(maxSpeed, speedIn(what)) > 10.0 * std::sqrt(2.0 * g * height) ? "blow-up" : "penetration")
                      : "other";
    out.detail = what;
  } catch (const StopRun&) {
    out.status = "failed";
    out.failure = "timeout";
    out.detail = "over " + std::to_string(static_cast<int>(maxWall)) + " s of wall time";
  }
  out.wall = std::chrono::duration<double>(Clock::now() - start).count();
  out.simulated = sim->time();
  out.steps = sim->stepCount();
  out.meanIterations = out.steps ? iterations / static_cast<double>(out.steps) : 0.0;
  if (out.status == "failed" && out.simulated <= 0.0) return out;

  const Diagnostics end = sim->diagnostics();
  out.volumeDrift = volume0 > 0 ? end.volume / volume0 - 1.0 : NAN;
  if (out.status != "failed") {
    // Fluid inside or behind the walls: further than half a layer outside the tank's interior.
    const Snapshot snap = sim->snapshot();
    const Box inner = scene.tank ? scene.tank->inner : scene.domain;
    for (std::size_t i = 0; i < snap.size(); ++i) {
      if (snap.types[i] != ParticleType::Fluid) continue;
      for (int k = 0; k < scene.dimension; ++k) {
        const bool open = k == up;  // the open top
        if (snap.positions[i][k] < inner.min[k] - 0.5 * spec.l0 || (!open && snap.positions[i][k] > inner.max[k] + 0.5 * spec.l0)) {
          ++out.lost;
          break;
        }
      }
    }
  }
  // Errors.
  if (c.damBreak && T.size() > 2 && T.back() >= 3.0) {
    const auto experiment = readMartinMoyce(shared + "/martin_moyce_1952.csv", 3.0);
    const FrontError e = surgeFrontError(T, Z, experiment);
    out.frontUnshifted = e.unshifted;
    out.frontShifted = e.shifted;
    out.frontShift = e.shift;
  }
  const ProbeStats stats = probeStats(pt, pv, exact, c.damBreak ? 0.0 : c.settle, rhoGH);
  if (stats.samples > 10) {
    out.noise = stats.noise;
    if (!c.damBreak) {
      out.bottomMeanError = stats.meanError;
      out.bottomRmsError = stats.rmsError;
    }
  }
  if (spec.series) {
    std::ostringstream name;
    name << c.name << "_" << spec.sourceWord() << "_" << spec.densityWord();
    if (spec.relaxation != 0.3) name << "_relax" << spec.relaxation;
    std::ofstream s(seriesDir / (name.str() + ".csv"));
    s << "time,p_over_exact\n";
    for (std::size_t i = 0; i < pt.size(); ++i) s << pt[i] << ',' << pv[i] / exact << '\n';
  }
  if (out.status != "failed") {
    const double lostFraction = out.fluid ? static_cast<double>(out.lost) / static_cast<double>(out.fluid) : 0.0;
    if (lostFraction > 0.005) {
      out.status = "failed";
      out.failure = "penetration";
      out.detail = std::to_string(out.lost) + " fluid particles inside or behind the walls at the end";
    } else if (std::abs(out.volumeDrift) > 0.05) {
      out.status = "failed";
      out.failure = "volume loss";
      out.detail = "volume estimate changed by " + std::to_string(100 * out.volumeDrift) + " %";
    } else if (maxSpeed > 10.0 * std::sqrt(2.0 * g * height)) {
      out.status = "failed";
      out.failure = "blow-up";
      out.detail = "particles reached " + std::to_string(maxSpeed) + " m/s";
    } else if (out.noise > (c.damBreak ? kNoiseDamBreak : kNoiseStill)) {
      out.status = "noisy";
    }
  }
  return out;
}

std::string csvField(double x) {
  if (!std::isfinite(x)) return "";
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

std::string quoted(std::string s) {
  for (char& ch : s)
    if (ch == '"' || ch == '\n' || ch == ',') ch = ch == ',' ? ';' : ' ';
  return "\"" + s + "\"";
}

const char* kHeader =
    "key,sweep,case,dimension,l0,fluid_particles,particles,source,density,method,relaxation,walls,solver,"
    "tolerance,step,courant,"
    "fixed_dt,"
    "status,failure,simulated_s,wall_s,wall_per_sim_s,particle_steps_per_s,steps,mean_iterations,"
    "front_error_unshifted,front_error_shifted,front_shift,bottom_mean_error,bottom_rms_error,pressure_noise,"
    "volume_drift,particles_lost,detail";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave_study: accuracy against cost, and stability, of the MPS methods (docs/accuracy.md)"};
  std::string out = "study", only;
  int jobs = 2;
  bool quick = false, list = false;
  double maxWall = 300.0;
  std::string assets = MPSCAVE_ASSETS, shared = MPSCAVE_SHARED_DATA;
  app.add_option("--out", out, "Output folder (runs.csv, series/); finished runs there are kept");
  app.add_option("--jobs", jobs, "Runs side by side (each single-threaded)")->check(CLI::Range(1, 64));
  app.add_flag("--quick", quick, "A small subset (2D, two resolutions, three methods): a few minutes");
  app.add_option("--only", only, "Only this case: dam_break_2d, still_2d, still_3d, dam_break_3d");
  app.add_flag("--list", list, "Print the plan and exit");
  app.add_option("--max-wall", maxWall, "Wall seconds after which a run is stopped (recorded as timeout)");
  app.add_option("--shared-data", shared, "Folder of martin_moyce_1952.csv");
  CLI11_PARSE(app, argc, argv);

  const std::vector<Case> cases = makeCases(assets, quick);
  std::map<std::string, const Case*> byName;
  for (const auto& c : cases) byName[c.name] = &c;
  std::vector<RunSpec> plan = makePlan(cases, quick);
  if (!only.empty()) {
    if (!byName.count(only)) {
      std::fprintf(stderr, "error: --only %s: not a case\n", only.c_str());
      return 2;
    }
    std::vector<RunSpec> kept;
    for (const auto& r : plan)
      if (r.caseName == only) kept.push_back(r);
    plan = kept;
  }
  if (list) {
    for (const auto& r : plan) std::printf("%-10s %s\n", r.sweep.c_str(), r.key().c_str());
    std::printf("%zu runs\n", plan.size());
    return 0;
  }
  fs::create_directories(fs::path(out) / "series");
  const fs::path csvPath = fs::path(out) / "runs.csv";
  std::set<std::string> done;
  if (fs::exists(csvPath)) {  // resume: keep what finished
    std::ifstream in(csvPath);
    std::string line;
    std::getline(in, line);
    if (line != kHeader) {
      std::fprintf(stderr, "error: %s has other columns; move it away to start afresh\n", csvPath.string().c_str());
      return 2;
    }
    while (std::getline(in, line))
      if (!line.empty()) done.insert(line.substr(0, line.find(',')));
  }
  std::vector<RunSpec> todo;
  for (const auto& r : plan)
    if (!done.count(r.key())) todo.push_back(r);
  std::ofstream csv(csvPath, std::ios::app);
  if (done.empty()) csv << kHeader << '\n' << std::flush;
  std::fprintf(stderr, "%zu runs planned, %zu already in %s, %zu to run with %d jobs\n", plan.size(), done.size(),
               csvPath.string().c_str(), todo.size(), jobs);

  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;
  double busy = 0.0;
  const auto start = Clock::now();
  auto worker = [&] {
    tbb::task_arena arena(1);
    for (std::size_t i = next++; i < todo.size(); i = next++) {
      const RunSpec& r = todo[i];
      const Case& c = *byName.at(r.caseName);
      Result res;
      arena.execute([&] { res = runOne(c, r, shared, fs::path(out) / "series", maxWall); });
      std::lock_guard<std::mutex> lock(mutex);
      const double perSim = res.simulated > 0 ? res.wall / res.simulated : NAN;
      csv << r.key() << ',' << r.sweep << ',' << r.caseName << ',' << c.base.dimension << ',' << r.l0 << ','
          << res.fluid << ',' << res.particles << ',' << r.sourceWord() << ',' << r.densityWord() << ','
          << r.method() << ',' << r.relaxation << ',' << r.walls << ',' << toString(r.solver) << ','
          << r.tolerance << ',' << (r.fixedDt > 0 ? "fixed" : "adaptive") << ','
          << (r.fixedDt > 0 ? "" : csvField(r.courant)) << ',' << (r.fixedDt > 0 ? csvField(r.fixedDt) : "")
          << ',' << res.status << ',' << res.failure << ',' << csvField(res.simulated) << ','
          << csvField(res.wall) << ',' << csvField(perSim) << ','
          << csvField(res.wall > 0
                          ? static_cast<double>(res.particles) * static_cast<double>(res.steps) / res.wall
                          : NAN)
          << ',' << res.steps << ',' << csvField(res.meanIterations) << ',' << csvField(res.frontUnshifted)
          << ',' << csvField(res.frontShifted) << ',' << csvField(res.frontShift) << ','
          << csvField(res.bottomMeanError) << ',' << csvField(res.bottomRmsError) << ','
          << csvField(res.noise) << ',' << csvField(res.volumeDrift) << ',' << res.lost << ','
          << quoted(res.detail) << '\n'
          << std::flush;
      ++finished;
      busy += res.wall;
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const double eta = elapsed / static_cast<double>(finished) * static_cast<double>(todo.size() - finished);
      std::fprintf(stderr, "[%zu/%zu] %-60s %-7s %-11s %6.1f s  (%.0f s left)\n", finished, todo.size(), r.key().c_str(),
                   res.status.c_str(), res.failure.c_str(), res.wall, eta);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  std::fprintf(stderr, "done: %zu runs in %.0f s of wall time (%.0f s of run time); %s\n", finished,
               std::chrono::duration<double>(Clock::now() - start).count(), busy, csvPath.string().c_str());
  return 0;
}
