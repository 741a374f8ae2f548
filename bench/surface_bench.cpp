// Surface reconstruction speed and quality. Prints tables; asserts nothing.
//
//   mpscave_bench_surface [--particles 50000,200000,500000] [--threads 1,2] [--scenes tank,dambreak]
//                         [--rasteriser blocks,openvdb] [--mesher blocks,openvdb] [--repeat 3] [--quality]
//                         [--snapshot out/particles_00140.vtu,...]
//
// Speed: ms per reconstruction split into rasterise / filter / mesh, triangles, active voxels, particles
// per second per core, peak memory. Quality (--quality): for candidate settings, the lattice ball's volume
// and radius errors and the still slab's flatness, with the time for a 50,000-particle tank, which is how
// the defaults were chosen (docs/water-surface.md).

#include <sys/resource.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/ParticleOutput.hpp"

using namespace mpscave;
using render::SurfaceSettings;

namespace {

constexpr double kL0 = 0.01;
constexpr double kPi = 3.14159265358979323846;

double peakMemoryMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

void add(sim::Snapshot& s, const Eigen::Vector3d& p) {
  s.positions.push_back(p.cast<float>());
  s.velocities.push_back(Eigen::Vector3f::Zero());
  s.types.push_back(sim::ParticleType::Fluid);
}

sim::Snapshot blank() {
  sim::Snapshot s;
  s.dimension = 3;
  s.l0 = kL0;
  return s;
}

/// Still water in a square tank, depth a third of the width: a jittered lattice (0.05 l0).
sim::Snapshot stillTank(std::size_t target) {
  sim::Snapshot s = blank();
  const int n = static_cast<int>(std::cbrt(3.0 * target));
  const int depth = std::max(1, static_cast<int>(target / (static_cast<double>(n) * n)));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < depth; ++k)
        add(s, kL0 * Eigen::Vector3d(i + 0.5 + u(rng), j + 0.5 + u(rng), k + 0.5 + u(rng)));
  return s;
}

/// A dam-break-like state: the collapsing column's Ritter profile h(x) = H (1 - x / L)^2 over a tank of
/// width W, particles on a disordered lattice (0.2 l0) under it, and 1 % of them thrown as spray ahead of
/// the front. Synthetic (a 500,000-particle simulation does not fit a benchmark's time), with the features
/// that cost a mesher: a thin tongue, a sloped surface and isolated drops.
sim::Snapshot damBreak(std::size_t target) {
  sim::Snapshot s = blank();
  // Volume = W * H * L / 3 with L = 2 H and W = H: N l0^3 = 2 H^3 / 3.
  const double H = std::cbrt(1.5 * target) * kL0, L = 2 * H, W = H;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.2, 0.2), unit(0.0, 1.0);
  for (double x = 0.5 * kL0; x < L; x += kL0) {
    const double h = H * (1 - x / L) * (1 - x / L);
    for (double y = 0.5 * kL0; y < W; y += kL0)
      for (double z = 0.5 * kL0; z < h; z += kL0)
        add(s, Eigen::Vector3d(x, y, z) + kL0 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  }
  const std::size_t spray = s.size() / 100;
  for (std::size_t i = 0; i < spray; ++i)
    add(s, Eigen::Vector3d(L * (0.9 + 0.3 * unit(rng)), W * unit(rng), 0.2 * H * unit(rng) + 2 * kL0));
  return s;
}

sim::Snapshot latticeBall(double radius) {
  sim::Snapshot s = blank();
  const int n = static_cast<int>(std::ceil(radius / kL0)) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Eigen::Vector3d q = kL0 * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        if (q.norm() <= radius) add(s, q);
      }
  return s;
}

struct Quality {
  double volumeError;  // %
  double worstVertex;  // l0
  double slabHeight;   // l0 above the top layer
  double slabSpread;   // l0
  bool closed;
};

Quality measureQuality(const SurfaceSettings& settings) {
  Quality q{};
  render::SurfaceReconstructor rec(settings);
  const sim::Snapshot ball = latticeBall(12 * kL0);
  const auto b = rec.reconstruct(ball);
  const double particleVolume = ball.size() * std::pow(kL0, 3);
  q.volumeError = 100.0 * (render::enclosedVolume(b->mesh) / particleVolume - 1.0);
  const double radius = std::cbrt(3.0 * particleVolume / (4.0 * kPi));
  for (const auto& p : b->mesh.positions)
    q.worstVertex = std::max(q.worstVertex, std::abs(p.cast<double>().norm() - radius) / kL0);
  q.closed = render::topologyDefects(b->mesh).closedAndConsistent();

  sim::Snapshot slab = blank();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j)
      for (int k = 0; k < 10; ++k)
        add(slab, kL0 * Eigen::Vector3d(i + 0.5 + u(rng), j + 0.5 + u(rng), k + 0.5 + u(rng)));
  const auto m = rec.reconstruct(slab);
  double sum = 0, sum2 = 0;
  int count = 0;
  for (const auto& p : m->mesh.positions) {
    if (p.z() < 5 * kL0 || p.x() < 3 * kL0 || p.x() > 27 * kL0 || p.y() < 3 * kL0 || p.y() > 27 * kL0)
      continue;
    sum += p.z();
    sum2 += p.z() * p.z();
    ++count;
  }
  const double mean = sum / count;
  q.slabHeight = (mean - 9.5 * kL0) / kL0;
  q.slabSpread = std::sqrt(std::max(0.0, sum2 / count - mean * mean)) / kL0;
  return q;
}

render::Surface timed(render::SurfaceReconstructor& rec, const sim::Snapshot& snap, int repeat) {
  render::Surface best = *rec.reconstruct(snap);  // warm-up: buffers sized
  for (int r = 0; r < repeat; ++r) {
    render::Surface s = *rec.reconstruct(snap);
    if (s.times.total() < best.times.total()) best = std::move(s);
  }
  return best;
}

void qualityTable(int repeat) {
  std::printf(
      "Quality against time (lattice ball r = 12 l0; still slab 30x30x10 l0; time: 50,000-particle tank, "
      "2 threads, best of %d)\n",
      repeat);
  std::printf("%-8s %5s %6s %6s %6s %5s | %8s %7s %7s %7s %6s | %8s %8s\n", "method", "voxel", "radius",
              "search", "passes", "adapt", "volume%", "worst", "slab_h", "slab_sd", "closed", "ms", "tris");
  const sim::Snapshot tank = stillTank(50000);
  struct Candidate {
    render::SurfaceMethod method;
    double voxel, radius, search;
    int passes;
    double adaptivity;
  };
  using M = render::SurfaceMethod;
  const std::vector<Candidate> candidates = {
      {M::Spheres, 1.0, 0.9, 0, 0, 0},    {M::Spheres, 0.5, 0.9, 0, 1, 0},
      {M::Spheres, 0.5, 0.9, 0, 4, 0},    {M::Smooth, 1.0, 0.5, 2.0, 0, 0},
      {M::Smooth, 1.0, 0.55, 2.0, 0, 0},  {M::Smooth, 1.0, 0.6, 2.0, 0, 0},
      {M::Smooth, 1.0, 0.6, 2.0, 1, 0},   {M::Smooth, 1.0, 0.55, 1.5, 0, 0},
      {M::Smooth, 0.75, 0.5, 2.0, 0, 0},  {M::Smooth, 0.75, 0.55, 2.0, 0, 0},
      {M::Smooth, 0.75, 0.55, 2.0, 1, 0}, {M::Smooth, 0.75, 0.6, 2.0, 1, 0},
      {M::Smooth, 0.5, 0.5, 2.0, 0, 0},   {M::Smooth, 0.5, 0.6, 2.0, 1, 0},
      {M::Smooth, 0.5, 0.5, 1.5, 1, 0},   {M::Smooth, 0.75, 0.55, 2.0, 1, 0.2},
  };
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  for (const auto& c : candidates) {
    SurfaceSettings s = SurfaceSettings::forMethod(c.method);
    s.voxelSize = c.voxel;
    s.particleRadius = c.radius;
    if (c.method == M::Smooth) s.searchRadius = c.search;
    s.smoothingPasses = c.passes;
    s.adaptivity = c.adaptivity;
    const Quality q = measureQuality(s);
    render::SurfaceReconstructor rec(s);
    const render::Surface t = timed(rec, tank, repeat);
    std::printf("%-8s %5.2f %6.2f %6.2f %6d %5.2f | %+8.2f %7.2f %7.3f %7.4f %6s | %8.1f %8zu\n",
                render::toString(c.method), c.voxel, c.radius, c.search, c.passes, c.adaptivity,
                q.volumeError, q.worstVertex, q.slabHeight, q.slabSpread, q.closed ? "yes" : "NO",
                t.times.total(), t.mesh.triangleCount());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave surface reconstruction benchmark"};
  std::vector<std::size_t> sizes{50000, 200000, 500000};
  std::vector<int> threadCounts{1, 2};
  std::vector<std::string> scenes{"tank", "dambreak"};
  std::vector<std::string> rasterisers{"blocks"};
  std::vector<std::string> meshers{"blocks"};
  int repeat = 3;
  bool quality = false;
  std::vector<std::string> snapshots;
  app.add_option("--particles", sizes, "Particle counts")->delimiter(',');
  app.add_option("--threads", threadCounts, "Thread counts")->delimiter(',');
  app.add_option("--scenes", scenes, "tank, dambreak")
      ->delimiter(',')
      ->check(CLI::IsMember({"tank", "dambreak"}));
  app.add_option("--rasteriser", rasterisers, "blocks, openvdb (side by side)")
      ->delimiter(',')
      ->check(CLI::IsMember({"blocks", "openvdb"}));
  app.add_option("--mesher", meshers,
                 "blocks, openvdb (side by side; the openvdb rasteriser's grid is always "
                 "meshed by openvdb)")
      ->delimiter(',')
      ->check(CLI::IsMember({"blocks", "openvdb"}));
  app.add_option("--repeat", repeat, "Timed repetitions per case (best is reported)");
  app.add_flag("--quality", quality, "Quality-against-time table of candidate settings");
  app.add_option("--snapshot", snapshots,
                 "Particle files written by simulate (.vtu), measured at their own l0 instead of --scenes")
      ->delimiter(',')
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);

  if (quality) {
    qualityTable(repeat);
    return 0;
  }
  const SurfaceSettings defaults;
  std::printf(
      "Surface reconstruction, default settings: %s, voxel %.2f l0, radius %.2f l0, search %.2f l0, %d "
      "smoothing pass(es), adaptivity %.2f; best of %d\n",
      render::toString(defaults.method), defaults.voxelSize, defaults.particleRadius, defaults.searchRadius,
      defaults.smoothingPasses, defaults.adaptivity, repeat);
  std::printf("%-9s %-8s %-8s %9s %3s | %10s %9s %8s %9s | %9s %9s %12s %9s\n", "scene", "raster", "mesher",
              "particles", "thr", "rasterise", "filter", "mesh", "total ms", "triangles", "voxels",
              "part/s/core", "peak MiB");
  struct Case {
    std::string name;
    sim::Snapshot snapshot;
  };
  std::vector<Case> cases;
  for (const auto& path : snapshots) cases.push_back({"file", sim::readVtu(path)});
  if (snapshots.empty())
    for (const auto& scene : scenes)
      for (std::size_t n : sizes) cases.push_back({scene, scene == "tank" ? stillTank(n) : damBreak(n)});
  for (const auto& [scene, snap] : cases)
    for (const auto& raster : rasterisers)
      for (const auto& mesher : meshers)
        for (int threads : threadCounts) {
          if (raster == "openvdb" && mesher == "blocks" && meshers.size() > 1) continue;  // the same case
          tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
          SurfaceSettings s = defaults;
          s.rasteriser = raster == "openvdb" ? render::Rasteriser::OpenVdb : render::Rasteriser::Blocks;
          s.mesher =
              mesher == "openvdb" || raster == "openvdb" ? render::Mesher::OpenVdb : render::Mesher::Blocks;
          render::SurfaceReconstructor rec(s);
          const render::Surface r = timed(rec, snap, repeat);
          std::printf("%-9s %-8s %-8s %9zu %3d | %10.1f %9.1f %8.1f %9.1f | %9zu %9zu %12.0f %9.0f\n",
                      scene.c_str(), raster.c_str(), render::toString(s.mesher), r.particles, threads,
                      r.times.rasterise, r.times.filter, r.times.mesh, r.times.total(),
                      r.mesh.triangleCount(), r.levelSet->activeVoxelCount(),
                      r.particles / (r.times.total() / 1000.0) / threads, peakMemoryMiB());
          std::fflush(stdout);
        }
  return 0;
}
