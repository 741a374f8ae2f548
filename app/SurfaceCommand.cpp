#include "SurfaceCommand.hpp"

#include <cstdio>

#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/ParticleOutput.hpp"

namespace mpscave::app {

render::SurfaceSettings surfaceSettingsFor(const sim::WaterSurface& w) {
  const auto method = w.method == "spheres" ? render::SurfaceMethod::Spheres : render::SurfaceMethod::Smooth;
  render::SurfaceSettings s = render::SurfaceSettings::forMethod(method);
  s.rasteriser = w.rasteriser == "openvdb" ? render::Rasteriser::OpenVdb : render::Rasteriser::Blocks;
  if (!w.lengthsInL0) {
    // Metres given: every length is then in metres, the method's defaults included (converted when used).
    s.lengthUnit = render::LengthUnit::Metre;
    if (!w.voxelSize || !w.particleRadius || (method == render::SurfaceMethod::Smooth && !w.searchRadius))
      throw std::invalid_argument(
          "/water_surface: with \"lengths\": \"m\", give voxel_size, particle_radius (and search_radius for "
          "smooth)");
  }
  if (w.voxelSize) s.voxelSize = *w.voxelSize;
  if (w.particleRadius) s.particleRadius = *w.particleRadius;
  if (w.searchRadius) s.searchRadius = *w.searchRadius;
  s.smoothingPasses = w.smoothingPasses;
  s.adaptivity = w.adaptivity;
  s.slabThickness = w.slabThickness;
  return s;
}

render::Surface reconstructFrom(render::SurfaceReconstructor& reconstructor, const sim::Snapshot& snapshot,
                                const std::string& source) {
  try {
    return *reconstructor.reconstruct(snapshot);
  } catch (const render::SurfaceInputError& e) {
    throw render::SurfaceInputError(source + ": " + e.what());
  }
}

int runSurfaceCommand(const SurfaceOptions& o) {
  if (!render::isMeshFileName(o.out))
    throw std::invalid_argument("--out " + o.out + ": expected a .ply or .obj file name");
  if (!o.vdb.empty() && !render::hasSuffix(o.vdb, ".vdb"))
    throw std::invalid_argument("--vdb " + o.vdb + ": expected a .vdb file name");
  const sim::Snapshot snapshot = sim::readVtu(o.snapshot);
  // The scene's section (or its defaults), the method word replaced if given: one path to the settings.
  sim::WaterSurface section = o.scene.empty() ? sim::WaterSurface{} : sim::loadScene(o.scene).waterSurface;
  if (o.method) section.method = *o.method;
  render::SurfaceSettings s = surfaceSettingsFor(section);
  if (o.voxelSize) s.voxelSize = *o.voxelSize;
  if (o.particleRadius) s.particleRadius = *o.particleRadius;
  if (o.searchRadius) s.searchRadius = *o.searchRadius;
  if (o.adaptivity) s.adaptivity = *o.adaptivity;
  if (o.slabThickness) s.slabThickness = *o.slabThickness;
  if (o.smoothingPasses) s.smoothingPasses = *o.smoothingPasses;

  render::SurfaceReconstructor reconstructor(s);
  const render::Surface surface = reconstructFrom(reconstructor, snapshot, o.snapshot);
  render::writeMesh(surface.mesh, o.out);
  if (!o.vdb.empty()) surface.levelSet->writeVdb(o.vdb);
  if (!o.quiet)
    std::fprintf(
        stderr,
        "%s: %zu fluid particles (t = %.4g s) -> %zu triangles, %zu vertices in %.1f ms (rasterise %.1f, "
        "filter %.1f, mesh %.1f); %s, voxel %.3g m\n",
        o.out.c_str(), surface.particles, surface.time, surface.mesh.triangleCount(),
        surface.mesh.vertexCount(), surface.times.total(), surface.times.rasterise, surface.times.filter,
        surface.times.mesh, render::toString(s.method), surface.levelSet->voxelSize());
  return 0;
}

}  // namespace mpscave::app
