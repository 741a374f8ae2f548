#include "CacheCommands.hpp"

#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "Interrupt.hpp"
#include "Progress.hpp"
#include "SceneGeometry.hpp"
#include "SurfaceCommand.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/ParticleCache.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

namespace mpscave::app {

namespace {

using json = nlohmann::json;

/// A surface mesh as a cache blob: u32 vertices, u32 indices, float positions, float normals, u32 indices.
std::string encodeMesh(const render::TriangleMesh& m) {
  std::string s;
  const auto put = [&](const void* p, std::size_t n) { s.append(static_cast<const char*>(p), n); };
  const std::uint32_t v = static_cast<std::uint32_t>(m.positions.size()), i = static_cast<std::uint32_t>(m.indices.size());
  put(&v, 4);
  put(&i, 4);
  for (const auto& p : m.positions) put(p.data(), 12);
  for (const auto& n : m.normals) put(n.data(), 12);
  put(m.indices.data(), m.indices.size() * 4);
  return s;
}

render::TriangleMesh decodeMesh(const std::string& s, const std::string& cache, std::size_t frame) {
  render::TriangleMesh m;
  std::uint32_t v = 0, i = 0;
  if (s.size() >= 8) {
    std::memcpy(&v, s.data(), 4);
    std::memcpy(&i, s.data() + 4, 4);
  }
  if (s.size() != 8 + 24ull * v + 4ull * i || i % 3 != 0)
    throw sim::InputError(cache, "frame " + std::to_string(frame), "its surface mesh is damaged");
  m.positions.resize(v);
  m.normals.resize(v);
  m.indices.resize(i);
  const char* p = s.data() + 8;
  for (auto& x : m.positions) {
    std::memcpy(x.data(), p, 12);
    p += 12;
  }
  for (auto& x : m.normals) {
    std::memcpy(x.data(), p, 12);
    p += 12;
  }
  std::memcpy(m.indices.data(), p, 4ull * i);
  for (const auto k : m.indices)
    if (k >= v) throw sim::InputError(cache, "frame " + std::to_string(frame), "its surface mesh is damaged");
  return m;
}

json vectorJson(const std::optional<Eigen::Vector3d>& v) {
  return v ? json::array({v->x(), v->y(), v->z()}) : json(nullptr);
}

std::optional<Eigen::Vector3d> vectorFrom(const json& j) {
  if (!j.is_array() || j.size() != 3) return std::nullopt;
  return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

/// The frames of a cache for the display loop; surfaces from the cache or rebuilt.
class CacheFrames final : public WaterFrames {
 public:
  explicit CacheFrames(const std::string& path) : path_(path), reader_(path) {
    std::string scene;
    try {
      const json meta = json::parse(reader_.header().metadata);
      readMetadata(meta);
      scene = meta.value("scene", std::string());
    } catch (const json::exception& e) {  // the header's CRC-less JSON edited or damaged: wrong types
      throw sim::InputError(path, "", std::string("damaged metadata in its header: ") + e.what());
    }
    if (reader_.frames() > 0) {
      const sim::Snapshot first = reader_.read(0).snapshot;
      for (const auto& p : first.positions) bounds_.extend(p);
    }
    // The scene's meshes, when its file is still where the bake read it.
    if (!scene.empty() && std::filesystem::exists(scene)) {
      const sim::Scene loaded = sim::loadScene(scene);
      statics_ = sceneStatics(loaded);
      if (loaded.dimension == 3) bodies_ = loaded.bodies;
    } else if (!scene.empty()) {
      std::fprintf(stderr, "warning: %s: the scene %s is gone; playing the water without its meshes\n",
                   path.c_str(), scene.c_str());
    }
  }

  const sim::ParticleCacheReader& reader() const { return reader_; }
  std::size_t count() const override { return reader_.frames(); }
  double time(std::size_t k) const override { return reader_.time(k); }
  Eigen::AlignedBox3f bounds() const override { return bounds_; }
  bool planar() const override { return reader_.header().dimension == 2; }
  std::optional<sim::Viewer> viewer() const override { return viewer_; }
  std::vector<render::SceneMesh> statics() const override { return statics_; }
  std::vector<sim::Body> bodies() const override { return bodies_; }
  render::TriangleMesh mesh(std::size_t k) override {
    const sim::CacheFrame f = reader_.read(k);
    if (!f.extra.empty()) return decodeMesh(f.extra, path_, k);
    if (!reconstructor_) reconstructor_ = std::make_unique<render::SurfaceReconstructor>(surfaceSettingsFor(section_));
    return reconstructFrom(*reconstructor_, f.snapshot, path_ + ", frame " + std::to_string(k)).mesh;
  }

 private:
  /// The bake's surface settings and viewer.
  void readMetadata(const json& meta) {
    const json& w = meta.value("water_surface", json::object());
    section_.method = w.value("method", section_.method);
    section_.rasteriser = w.value("rasteriser", section_.rasteriser);
    section_.lengthsInL0 = w.value("lengths_in_l0", true);
    if (w.contains("voxel_size") && !w["voxel_size"].is_null())
      section_.voxelSize = w["voxel_size"].get<double>();
    if (w.contains("particle_radius") && !w["particle_radius"].is_null())
      section_.particleRadius = w["particle_radius"].get<double>();
    if (w.contains("search_radius") && !w["search_radius"].is_null())
      section_.searchRadius = w["search_radius"].get<double>();
    section_.smoothingPasses = w.value("smoothing_passes", section_.smoothingPasses);
    section_.adaptivity = w.value("adaptivity", section_.adaptivity);
    section_.slabThickness = w.value("slab_thickness", section_.slabThickness);
    if (meta.contains("viewer")) {
      sim::Viewer v;
      v.position = vectorFrom(meta["viewer"].value("position", json(nullptr)));
      v.lookAt = vectorFrom(meta["viewer"].value("look_at", json(nullptr)));
      viewer_ = v;
    }
  }

  std::string path_;
  sim::ParticleCacheReader reader_;
  sim::WaterSurface section_;
  std::optional<sim::Viewer> viewer_;
  std::vector<sim::Body> bodies_;
  std::vector<render::SceneMesh> statics_;
  Eigen::AlignedBox3f bounds_;
  std::unique_ptr<render::SurfaceReconstructor> reconstructor_;
};

}  // namespace

int runBakeCommand(const BakeOptions& o) {
  const sim::Scene scene = sim::loadScene(o.scene);
  if (o.out.empty()) throw std::invalid_argument("--out CACHE is required");
  std::unique_ptr<tbb::global_control> threads;
  if (o.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(o.threads));
  auto sim = createSimulation(scene);
  const sim::Snapshot initial = sim->snapshot();
  const sim::WaterSurface& w = scene.waterSurface;
  json meta = {{"scene", o.scene},
               {"description", scene.description},
               {"output_interval", scene.outputInterval},
               {"meshes", o.meshes},
               {"water_surface",
                {{"method", w.method},
                 {"rasteriser", w.rasteriser},
                 {"lengths_in_l0", w.lengthsInL0},
                 {"voxel_size", w.voxelSize ? json(*w.voxelSize) : json(nullptr)},
                 {"particle_radius", w.particleRadius ? json(*w.particleRadius) : json(nullptr)},
                 {"search_radius", w.searchRadius ? json(*w.searchRadius) : json(nullptr)},
                 {"smoothing_passes", w.smoothingPasses},
                 {"adaptivity", w.adaptivity},
                 {"slab_thickness", w.slabThickness}}},
               {"viewer", {{"position", vectorJson(scene.viewer.position)}, {"look_at", vectorJson(scene.viewer.lookAt)}}}};
  sim::CacheHeader header;
  header.dimension = initial.dimension;
  header.l0 = initial.l0;
  header.types = initial.types;
  header.metadata = meta.dump();
  sim::ParticleCacheWriter writer(o.out, header);
  std::unique_ptr<render::SurfaceReconstructor> surface;
  if (o.meshes) surface = std::make_unique<render::SurfaceReconstructor>(surfaceSettingsFor(w));
  const double until = o.until >= 0 ? o.until : scene.endTime;
  Progress progress(until, stderr);
  const auto started = std::chrono::steady_clock::now();
  sim::RunCallbacks callbacks;
  if (!o.quiet)
    callbacks.onStep = [&](const sim::StepReport& r, const sim::Simulation& s) {
      progress.update(s.time(), s.stepCount(), "frame " + std::to_string(writer.frames()) + ", dt " +
                                                    std::to_string(r.dt * 1000).substr(0, 5) + " ms");
    };
  callbacks.onOutput = [&](const sim::Simulation& s, const sim::StepReport&) {
    const sim::Snapshot snap = s.snapshot();
    writer.add(snap, surface ? encodeMesh(surface->reconstruct(snap)->mesh) : std::string());
  };
  callbacks.stop = interrupted;
  sim::RunSummary run;
  try {
    run = sim::runSimulation(*sim, until, callbacks);
  } catch (const sim::SimulationFailure&) {
    if (!o.quiet) progress.finish();
    std::fprintf(stderr, "%s: %zu frames kept before the failure\n", o.out.c_str(), writer.frames());
    throw;
  }
  if (!o.quiet) progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (run.stopped)
    std::fprintf(stderr, "interrupted by %s at t = %.3g s: the frames written are whole\n", interruptName(),
                 run.simulatedTime);
  std::fprintf(
      stderr,
      "%s: %zu frames to %.3g s%s, %.2f MB (%.1fx smaller than raw) in %.1f s, %zu fluid particles at the "
      "end\n",
      o.out.c_str(), writer.frames(), run.stopped ? run.simulatedTime : until,
      o.meshes ? " with surface meshes" : "", writer.bytes() / 1e6,
      static_cast<double>(writer.rawBytes()) /
          static_cast<double>(std::max<std::uint64_t>(writer.bytes(), 1)),
      seconds, sim->particleCount(sim::ParticleType::Fluid));
  return run.stopped ? interruptedExitCode() : 0;
}

int runPlayCommand(const PlayOptions& o) {
  if (o.render.display.empty()) throw std::invalid_argument("--display is required");
  CacheFrames frames(o.cache);
  if (!frames.reader().problem().empty()) {
    if (frames.count() == 0)
      throw sim::InputError(o.cache, "", frames.reader().problem() + "; no frame before it to play");
    std::fprintf(stderr, "warning: %s: %s; playing the %zu frames before it (to %.3g s)\n", o.cache.c_str(),
                 frames.reader().problem().c_str(), frames.count(), frames.time(frames.count() - 1));
  }
  if (!o.render.quiet)
    std::fprintf(stderr, "%s: %zu frames, %.3g to %.3g s, %s\n", o.cache.c_str(), frames.count(), frames.time(0),
                 frames.time(frames.count() - 1), frames.planar() ? "2D" : "3D");
  return renderWaterFrames(o.render, frames, o.speed);
}

}  // namespace mpscave::app
