// Renderer speed: ms per view at 1280 x 1024 with a ~100,000-triangle water mesh in a furnished room, for
// 1 view and for 8 views of one frame (4 walls x 2 eyes). Per-frame work (mesh upload, the sun's shadow
// map) happens once per frame, so 8 views should cost less than 8 times one. Prints a table.
//   mpscave_bench_render [--size 1280x1024] [--frames 3] [--samples 4]

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "mpscave/render/Camera.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/Renderer.hpp"
#include "mpscave/render/Surface.hpp"

using namespace mpscave;
using Clock = std::chrono::steady_clock;

namespace {

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

/// A wavy pool of water, meshed by the project's reconstructor (about 100,000 triangles at the default
/// voxel).
render::TriangleMesh waterMesh() {
  sim::Snapshot s;
  s.dimension = 3;
  s.l0 = 0.02;
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  for (int i = 0; i < 128; ++i)
    for (int j = 0; j < 128; ++j) {
      const float x = 0.02f * i - 1.28f, y = 0.02f * j - 1.28f;
      const float h =
          0.3f + 0.05f * std::sin(4.0f * x) * std::cos(3.0f * y) + 0.03f * std::sin(9.0f * x + 5.0f * y);
      for (float z = 0.01f; z < h; z += 0.02f) {
        s.positions.emplace_back(x + 0.02f * u(rng), y + 0.02f * u(rng), z + 0.02f * u(rng));
        s.velocities.emplace_back(0.0f, 0.0f, 0.0f);
        s.types.push_back(sim::ParticleType::Fluid);
      }
    }
  render::SurfaceSettings settings;
  return render::SurfaceReconstructor(settings).reconstruct(s)->mesh;
}

/// A 4 x 4 x 2.6 m room: walls, a table and four chairs, a door frame.
std::vector<render::SceneMesh> furnishedRoom() {
  using V = Eigen::Vector3f;
  std::vector<render::SceneMesh> m;
  const V wall(0.82f, 0.80f, 0.74f), wood(0.45f, 0.28f, 0.15f), dark(0.2f, 0.2f, 0.22f);
  m.push_back({"wall_back", render::boxMesh({-2.0f, 2.0f, 0.0f}, {2.0f, 2.1f, 2.6f}), wall});
  m.push_back({"wall_left", render::boxMesh({-2.1f, -2.0f, 0.0f}, {-2.0f, 2.0f, 2.6f}), wall});
  m.push_back({"wall_right", render::boxMesh({2.0f, -2.0f, 0.0f}, {2.1f, 2.0f, 2.6f}), wall});
  m.push_back({"table_top", render::boxMesh({-0.6f, -0.4f, 0.72f}, {0.6f, 0.4f, 0.76f}), wood});
  for (float sx : {-1.0f, 1.0f})
    for (float sy : {-1.0f, 1.0f}) {
      m.push_back({"table_leg",
                   render::boxMesh({0.55f * sx - 0.03f, 0.35f * sy - 0.03f, 0.0f},
                                   {0.55f * sx + 0.03f, 0.35f * sy + 0.03f, 0.72f}),
                   wood});
      const V c(0.9f * sx, 0.55f * sy, 0.0f);
      m.push_back(
          {"chair_seat", render::boxMesh(c + V(-0.2f, -0.2f, 0.43f), c + V(0.2f, 0.2f, 0.47f)), dark});
      m.push_back({"chair_back",
                   render::boxMesh(c + V(0.17f * sx, -0.2f, 0.47f), c + V(0.2f * sx + 0.001f, 0.2f, 0.9f)),
                   dark});
    }
  m.push_back({"door_frame_l", render::boxMesh({-0.55f, 1.95f, 0.0f}, {-0.45f, 2.15f, 2.1f}), wood});
  m.push_back({"door_frame_r", render::boxMesh({0.45f, 1.95f, 0.0f}, {0.55f, 2.15f, 2.1f}), wood});
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave renderer benchmark"};
  std::string size = "1280x1024";
  int frames = 3, samples = 4;
  app.add_option("--size", size, "View size WIDTHxHEIGHT");
  app.add_option("--frames", frames, "Frames per case (the best is reported)");
  app.add_option("--samples", samples, "MSAA samples");
  CLI11_PARSE(app, argc, argv);
  int w = 1280, h = 1024;
  std::sscanf(size.c_str(), "%dx%d", &w, &h);

  const render::TriangleMesh water = waterMesh();
  const auto room = furnishedRoom();
  std::size_t roomTriangles = 0;
  for (const auto& m : room) roomTriangles += m.mesh.triangleCount();
  auto context = render::EglContext::create();
  render::RenderSettings settings;
  settings.samples = samples;
  render::Renderer renderer(*context, settings);
  renderer.setSceneMeshes(room);
  std::printf("%s\nwater %zu triangles, room %zu triangles, %dx%d per view, %d samples, best of %d frames\n",
              context->description().c_str(), water.triangleCount(), roomTriangles, w, h, samples, frames);

  // 8 views: a viewer at 1.6 m in the room, 4 directions (the walls) x 2 eyes 64 mm apart.
  std::vector<render::View> views;
  const Eigen::Vector3f head(0.0f, -1.2f, 1.6f);
  for (int wall = 0; wall < 4; ++wall) {
    const float a = 1.5708f * wall;
    const Eigen::Vector3f forward(std::sin(a), std::cos(a), -0.35f);
    const Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitZ()).normalized();
    for (int eye = 0; eye < 2; ++eye) {
      render::View v;
      const Eigen::Vector3f e = head + (eye ? 0.032f : -0.032f) * right;
      v.view = render::lookAt(e, e + forward, Eigen::Vector3f::UnitZ());
      v.projection = render::projectionFromTangents({-1.0f, 1.0f, -0.8f, 0.8f}, 0.05f, 50.0f);
      v.viewport = {0, 0, w, h};
      v.target = static_cast<int>(views.size());
      views.push_back(v);
    }
  }
  std::printf("%6s | %10s %12s %12s %14s\n", "views", "upload ms", "frame ms", "ms per view",
              "vs 1 view x N");
  double single = 0.0;
  for (int n : {1, 8}) {
    std::vector<render::View> frameViews(views.begin(), views.begin() + n);
    std::vector<render::TargetSize> targets(static_cast<std::size_t>(n), {w, h});
    double best = 1e30, upload = 0.0;
    for (int f = 0; f < frames + 1; ++f) {  // the first frame warms up (shader compilation, allocation)
      auto t0 = Clock::now();
      renderer.setWater(water);  // the per-frame mesh upload of a live run
      const double up = msSince(t0);
      t0 = Clock::now();
      renderer.renderFrame(frameViews, targets);
      const double ms = msSince(t0) + up;
      if (f > 0 && ms < best) best = ms, upload = up;
    }
    if (n == 1) single = best;
    std::printf("%6d | %10.1f %12.1f %12.1f %13.2fx\n", n, upload, best, best / n, best / (n * single));
    std::fflush(stdout);
  }
  return 0;
}
