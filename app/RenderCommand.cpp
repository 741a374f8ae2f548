#include "RenderCommand.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "SurfaceCommand.hpp"
#include "mpscave/render/Camera.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/MeshImport.hpp"
#include "mpscave/render/Renderer.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/ParticleOutput.hpp"

namespace mpscave::app {
namespace {

Eigen::Vector3f vector3(const std::vector<double>& v, const char* option) {
  if (v.size() != 3) throw std::invalid_argument(std::string(option) + " expects x,y,z");
  return Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
}

}  // namespace

int runRenderCommand(const RenderOptions& o) {
  if (o.mesh.empty() == o.snapshot.empty()) throw std::invalid_argument("give one of --mesh and --snapshot");
  if (!render::hasSuffix(o.out, ".png"))
    throw std::invalid_argument("--out " + o.out + ": expected a .png file name");
  int width = 0, height = 0;
  if (std::sscanf(o.size.c_str(), "%dx%d", &width, &height) != 2 || width < 8 || height < 8 ||
      width > 16384 || height > 16384)
    throw std::invalid_argument("--size " + o.size + ": expected WIDTHxHEIGHT, e.g. 1280x1024");

  // Load everything before the GPU: bad input is reported first.
  render::TriangleMesh water;
  std::optional<sim::Snapshot> snapshot;
  bool planar = false;
  if (!o.mesh.empty()) {
    water = render::hasSuffix(o.mesh, ".ply") ? render::readPly(o.mesh)
                                              : render::importMesh(o.mesh, {1.0, render::UpAxis::Z}).mesh;
  } else {
    snapshot = sim::readVtu(o.snapshot);
    planar = snapshot->dimension == 2;
    if (o.particles.empty()) {
      render::SurfaceSettings s = o.scene.empty() ? render::SurfaceSettings{}
                                                  : surfaceSettingsFor(sim::loadScene(o.scene).waterSurface);
      water = render::SurfaceReconstructor(s).reconstruct(*snapshot)->mesh;
    }
  }
  if (!o.up.empty()) planar = o.up == "y";  // y up: the 2D slabs' convention
  const Eigen::Vector3f up = planar ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitZ();
  std::vector<render::SceneMesh> statics;
  for (const auto& path : o.statics) {
    render::ImportOptions io;
    io.scale = o.staticScale;
    io.fileUp = o.staticUp == "z" ? render::UpAxis::Z : render::UpAxis::Y;
    io.sceneUp = planar ? render::UpAxis::Y : render::UpAxis::Z;
    statics.push_back(render::importMesh(path, io));
  }

  // The content's bounds place the ground and the default camera.
  Eigen::AlignedBox3f box;
  for (const auto& p : water.positions) box.extend(p);
  if (snapshot && !o.particles.empty())
    for (std::size_t i = 0; i < snapshot->size(); ++i)
      if (o.allParticles || snapshot->types[i] == sim::ParticleType::Fluid)
        box.extend(snapshot->positions[i]);
  for (const auto& m : statics)
    for (const auto& p : m.mesh.positions) box.extend(p);
  if (box.isEmpty()) box.extend(Eigen::Vector3f::Zero());
  const Eigen::Vector3f centre = box.center();
  const float radius = std::max(0.5f * box.diagonal().norm(), 0.05f);

  render::RenderSettings settings;
  settings.up = up;
  settings.samples = o.samples;
  settings.groundOrigin = centre;
  settings.groundOrigin[planar ? 1 : 2] = box.min()[planar ? 1 : 2];
  settings.checkerSize = std::pow(10.0f, std::round(std::log10(radius / 4.0f)));
  Eigen::Vector3f eye, target = o.target.empty() ? centre : vector3(o.target, "--target");
  if (!o.eye.empty()) {
    eye = vector3(o.eye, "--eye");
  } else {  // 30 degrees above, from the front-right
    const float d = 1.1f * radius / std::tan(0.5f * static_cast<float>(o.fov) * 3.14159265f / 180.0f);
    eye = planar ? Eigen::Vector3f(centre + d * Eigen::Vector3f(0.35f, 0.5f, 0.79f).normalized())
                 : Eigen::Vector3f(centre + d * Eigen::Vector3f(0.55f, -0.7f, 0.45f).normalized());
  }

  const auto started = std::chrono::steady_clock::now();
  auto context = render::EglContext::create();
  render::Renderer renderer(*context, settings);
  if (!water.empty()) renderer.setWater(water);
  renderer.setSceneMeshes(statics);
  if (snapshot && !o.particles.empty()) {
    render::ParticleColouring c;
    c.field = o.particles;
    c.fluidOnly = !o.allParticles;
    renderer.setParticles(*snapshot, c);
  }
  render::View v;
  v.view = render::lookAt(eye, target, up);
  v.projection = render::projectionFromTangents(
      render::symmetricTangents(static_cast<float>(o.fov) * 3.14159265f / 180.0f,
                                static_cast<float>(width) / height),
      0.01f * radius, 100.0f * radius);
  v.viewport = {0, 0, width, height};
  const render::Image image = renderer.renderFrame({v}, {{width, height}}).front();
  render::writePng(image, o.out);
  if (!o.quiet) {
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    std::fprintf(stderr, "%s: %dx%d, %zu water triangles%s in %.0f ms on %s\n", o.out.c_str(), width, height,
                 water.triangleCount(), o.particles.empty() ? "" : (", particles by " + o.particles).c_str(),
                 ms, context->description().c_str());
    if (!o.particles.empty()) {
      const auto [lo, hi] = renderer.particleRange();
      std::fprintf(stderr, "colour legend: %s from %g to %g\n", o.particles.c_str(), lo, hi);
    }
  }
  return 0;
}

}  // namespace mpscave::app
