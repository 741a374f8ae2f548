#include "RunCommand.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "SceneGeometry.hpp"
#include "SurfaceCommand.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Simulation.hpp"
#include "mpscave/vr/Display.hpp"

namespace mpscave::app {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Meshed {
  render::TriangleMesh mesh;
  std::vector<Eigen::Vector3d> bodyCentres;  ///< of the snapshot it was made from
  double time = 0.0;
  std::uint64_t version = 0;  ///< which snapshot it was made from (1, 2, ...)
};

/// The simulation and surface threads, feeding the display loop as WaterFrames.
class Pipeline final : public WaterFrames {
 public:
  Pipeline(const sim::Scene& scene, SceneGeometry geometry, bool lockStep, double interval, std::size_t frames)
      : scene_(scene), lockStep_(lockStep), interval_(interval), frames_(frames),
        surface_(surfaceSettingsFor(scene.waterSurface)), sim_(createSimulation(scene, geometry)),
        statics_(std::move(geometry.statics)), solids_(std::move(geometry.solids)) {
    const sim::Snapshot s = sim_->snapshot();
    for (const auto& p : s.positions) bounds_.extend(p);
    fluid_ = maxFluid_ = sim_->particleCount(sim::ParticleType::Fluid);  // before the threads start
    end_ = scene.endTime;
  }
  ~Pipeline() override { stopThreads(); }

  void setPaused(bool paused) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (paused == paused_) return;
    paused_ = paused;
    if (paused)
      pausedAt_ = Clock::now();
    else
      start_ += Clock::now() - pausedAt_;  // the paced clock skips the pause
    changed_.notify_all();
  }

  /// The scene from t = 0: the threads stop, a new simulation starts (live sources only).
  void restart() override {
    stopThreads();
    sim_ = sim::Simulation::create(scene_, solids_);
    pending_.clear();
    meshes_.clear();
    meshBase_ = 0;
    latestSnapshot_.reset();
    latestMesh_.reset();
    shownVersion_ = published_ = skipped_ = steps_ = surfaces_ = 0;
    simTime_ = surfaceMs_ = pacedSeconds_ = 0.0;
    stop_ = simDone_ = surfaceDone_ = paused_ = false;
    failure_ = nullptr;
    requested_ = 1;
    ++restarts_;
    std::fprintf(stderr, "scene restarted\n");
    start();
  }

  /// The simulation's clock starts here: after the GL context, shaders and windows exist.
  void start() override {
    if (simThread_.joinable()) return;
    start_ = Clock::now();
    simThread_ = std::thread([this] { simulate(); });
    surfaceThread_ = std::thread([this] { reconstruct(); });
  }

  std::size_t count() const override { return frames_; }
  double time(std::size_t k) const override { return static_cast<double>(k) * interval_; }
  Eigen::AlignedBox3f bounds() const override { return bounds_; }
  bool planar() const override { return scene_.dimension == 2; }
  std::optional<sim::Viewer> viewer() const override { return scene_.viewer; }
  std::vector<render::SceneMesh> statics() const override { return statics_; }
  std::vector<sim::Body> bodies() const override {
    return scene_.dimension == 3 ? scene_.bodies : std::vector<sim::Body>{};
  }
  double newestTime() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return shownTime_;
  }
  std::vector<Eigen::Vector3d> shownBodyCentres() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return shownBodies_;
  }
  bool live() const override { return !lockStep_; }

  /// Lock step: the mesh of frame k (waits for it).
  render::TriangleMesh mesh(std::size_t k) override {
    std::unique_lock<std::mutex> lock(mutex_);
    requested_ = std::max(requested_, k + 2);  // let the simulation work one frame ahead
    changed_.notify_all();
    changed_.wait(lock, [&] { return failure_ || meshes_.size() > k - meshBase_ || surfaceDone_; });
    if (failure_) std::rethrow_exception(failure_);
    if (meshes_.size() <= k - meshBase_) throw std::runtime_error("the simulation ended before frame " + std::to_string(k));
    render::TriangleMesh m = std::move(meshes_[k - meshBase_].mesh);
    shownBodies_ = meshes_[k - meshBase_].bodyCentres;
    // Frames before k are not asked for again.
    while (meshBase_ < k + 1 && !meshes_.empty()) {
      meshes_.pop_front();
      ++meshBase_;
    }
    changed_.notify_all();
    return m;
  }

  std::optional<render::TriangleMesh> newest() override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failure_) std::rethrow_exception(failure_);
    if (!latestMesh_ || latestMesh_->version == shownVersion_) return std::nullopt;
    shownVersion_ = latestMesh_->version;
    shownTime_ = latestMesh_->time;
    shownBodies_ = latestMesh_->bodyCentres;
    return latestMesh_->mesh;
  }
  bool ended() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return surfaceDone_ && (!latestMesh_ || latestMesh_->version == shownVersion_);
  }

  std::string report() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    const double wall = secondsSince(start_);
    nlohmann::json j = {{"mode", lockStep_ ? "lock-step" : "live"},
                        {"simulated_s", simTime_},
                        {"steps", steps_},
                        {"simulated_s_per_wall_s", wall > 0 ? simTime_ / wall : 0.0},
                        {"steps_per_s", wall > 0 ? static_cast<double>(steps_) / wall : 0.0},
                        {"paced_s", pacedSeconds_},
                        {"snapshots", published_},
                        {"skipped_snapshots", skipped_},
                        {"surface_ms", surfaces_ ? surfaceMs_ / static_cast<double>(surfaces_) : 0.0},
                        {"fluid_particles", fluid_},
                        {"restarts", restarts_},
                        {"max_fluid_particles", maxFluid_}};
    return j.dump();
  }

  void stopThreads() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    if (simThread_.joinable()) simThread_.join();
    if (surfaceThread_.joinable()) surfaceThread_.join();
  }

  void rethrowFailure() const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  /// Lock step: publishes the state at t = k interval for every k, when asked. Live: publishes the first
  /// state at or after each k interval, paced to real time. Live steps are not cut to land on the frame
  /// times: landing on every frame cuts an interval's last step short, up to one step more per frame
  /// (flood_room knee-deep at Courant 0.2 and 30 frames per second: 162 steps per simulated second
  /// instead of 146).
  void simulate() {
    try {
      for (std::size_t k = 0;; ++k) {
        if (!lockStep_ && k > 0)  // the state published last may lie past several frame times
          k = std::max(k, static_cast<std::size_t>(sim_->time() / interval_ + 1e-9) + 1);
        const double target = static_cast<double>(k) * interval_;
        if (target > end_ + 1e-12 || (lockStep_ && k >= frames_)) break;
        if (lockStep_) {  // wait until the render thread gets near this frame
          std::unique_lock<std::mutex> lock(mutex_);
          changed_.wait(lock, [&] { return stop_ || requested_ > k; });
          if (stop_) break;
        }
        while (sim_->time() < target - 1e-12) {
          {
            std::unique_lock<std::mutex> lock(mutex_);
            changed_.wait(lock, [&] { return stop_ || !paused_; });
            if (stop_) return;
          }
          sim_->step((lockStep_ ? target : end_) - sim_->time());
          std::lock_guard<std::mutex> lock(mutex_);
          ++steps_;
          simTime_ = sim_->time();
          fluid_ = sim_->particleCount(sim::ParticleType::Fluid);  // inflows and outflows change it
          maxFluid_ = std::max(maxFluid_, fluid_);
          if (stop_) return;
        }
        if (!lockStep_) {  // never ahead of the wall clock
          std::unique_lock<std::mutex> lock(mutex_);
          const double ahead = sim_->time() - secondsSince(start_);
          if (ahead > 0) {
            pacedSeconds_ += ahead;
            changed_.wait_for(lock, std::chrono::duration<double>(ahead), [&] { return stop_; });
            if (stop_) break;
          }
        }
        auto snap = std::make_shared<const sim::Snapshot>(sim_->fluidSnapshot());  // for the surface alone
        std::lock_guard<std::mutex> lock(mutex_);
        if (lockStep_) {
          pending_.push_back(snap);
        } else {
          latestSnapshot_ = snap;
        }
        ++published_;
        changed_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      failure_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    simDone_ = true;
    changed_.notify_all();
  }

  /// Turns snapshots into meshes: every one in lock step, the newest live.
  void reconstruct() {
    std::uint64_t seen = 0;
    try {
      while (true) {
        std::shared_ptr<const sim::Snapshot> snap;
        {
          std::unique_lock<std::mutex> lock(mutex_);
          changed_.wait(lock, [&] {
            return stop_ || failure_ || !pending_.empty() || (latestSnapshot_ && published_ > seen) || simDone_;
          });
          if (stop_ || failure_) break;
          if (lockStep_) {
            if (pending_.empty()) break;  // simDone_
            snap = pending_.front();
            pending_.pop_front();
            ++seen;
          } else {
            if (!(latestSnapshot_ && published_ > seen)) break;  // simDone_ and nothing new
            skipped_ += published_ - seen - 1;
            seen = published_;
            snap = latestSnapshot_;
          }
        }
        const auto t0 = Clock::now();
        Meshed m;
        m.mesh = surface_.reconstruct(*snap)->mesh;
        m.bodyCentres = snap->bodyCentres;
        m.time = snap->time;
        m.version = seen;
        std::lock_guard<std::mutex> lock(mutex_);
        surfaceMs_ += 1000.0 * secondsSince(t0);
        ++surfaces_;
        if (lockStep_)
          meshes_.push_back(std::move(m));
        else
          latestMesh_ = std::move(m);
        changed_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!failure_) failure_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    surfaceDone_ = true;
    changed_.notify_all();
  }

  const sim::Scene scene_;
  const bool lockStep_;
  const double interval_;
  const std::size_t frames_;
  double end_ = 0.0;
  std::size_t fluid_ = 0, maxFluid_ = 0;
  render::SurfaceReconstructor surface_;
  std::unique_ptr<sim::Simulation> sim_;
  std::vector<render::SceneMesh> statics_;
  std::vector<sim::SolidShape> solids_;  // for a restart
  Eigen::AlignedBox3f bounds_;
  Clock::time_point start_;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool stop_ = false, simDone_ = false, surfaceDone_ = false, paused_ = false;
  Clock::time_point pausedAt_;
  int restarts_ = 0;
  std::exception_ptr failure_;
  std::size_t requested_ = 1;  // lock step: frames the render thread has asked for (plus one ahead)
  std::deque<std::shared_ptr<const sim::Snapshot>> pending_;
  std::deque<Meshed> meshes_;
  std::size_t meshBase_ = 0;
  std::shared_ptr<const sim::Snapshot> latestSnapshot_;
  std::optional<Meshed> latestMesh_;
  double shownTime_ = 0.0;  // of the mesh newest() returned last
  std::vector<Eigen::Vector3d> shownBodies_;  // the bodies' centres with the mesh returned last
  std::uint64_t shownVersion_ = 0;
  std::uint64_t published_ = 0, skipped_ = 0, steps_ = 0, surfaces_ = 0;
  double simTime_ = 0.0, surfaceMs_ = 0.0, pacedSeconds_ = 0.0;
  std::thread simThread_, surfaceThread_;
};

}  // namespace

int runRunCommand(const RunOptions& o) {
  const sim::Scene scene = sim::loadScene(o.scene);
  if (o.render.display.empty()) throw std::invalid_argument("--display is required");
  RenderOptions r = o.render;
  r.scene = o.scene;
  r.window = !o.offscreen;
  if (o.offscreen && r.out.empty()) throw std::invalid_argument("--offscreen needs --out DIR");
  if (o.offscreen && vr::loadDisplay(r.display).type == vr::DisplayType::OpenXr)
    throw std::invalid_argument(r.display + ": an OpenXR display is live (drop --offscreen); for off-screen images "
                                "of the HMD's views use --display assets/displays/hmd.json");
  std::unique_ptr<tbb::global_control> threads;
  if (o.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(o.threads));
  const double interval = 1.0 / r.fps;
  const std::size_t inScene = static_cast<std::size_t>(scene.endTime / interval + 1e-9) + 1;  // t = 0 .. end
  const std::size_t frames = r.frames > 0 ? std::min(static_cast<std::size_t>(r.frames), inScene) : inScene;
  if (o.offscreen && r.loop && r.frames <= 0)
    throw std::invalid_argument("--loop off-screen needs --frames N (it would never end)");
  if (o.offscreen && !r.loop) r.frames = static_cast<int>(frames);
  Pipeline pipeline(scene, loadSceneGeometry(scene), o.offscreen, interval, frames);
  try {
    const int code = renderWaterFrames(r, pipeline, 1.0);
    pipeline.rethrowFailure();
    return code;
  } catch (const sim::SimulationFailure& f) {
    std::fprintf(stderr, "error: %s\n", f.what());
    return 4;
  }
}

}  // namespace mpscave::app
