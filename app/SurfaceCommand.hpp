#pragma once
// `mpscave surface SNAPSHOT.vtu --out MESH.ply [--vdb GRID.vdb]`, and the scene's /water_surface section
// turned into the render layer's settings (also used by `simulate --surface`).

#include <optional>
#include <string>

#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Scene.hpp"

namespace mpscave::app {

/// The scene file's /water_surface section as reconstruction settings (unset lengths: the method's defaults).
render::SurfaceSettings surfaceSettingsFor(const sim::WaterSurface& section);

/// reconstructor.reconstruct(snapshot) (never cancelled), its SurfaceInputError naming `source`: the file
/// the snapshot came from, and the frame.
render::Surface reconstructFrom(render::SurfaceReconstructor& reconstructor, const sim::Snapshot& snapshot,
                                const std::string& source);

struct SurfaceOptions {
  std::string snapshot;  ///< .vtu written by `mpscave simulate`
  std::string out;       ///< .ply or .obj
  std::string vdb;       ///< optional .vdb of the level set
  std::string scene;     ///< optional: take the settings from this scene's /water_surface
  // Command-line overrides (lengths in l0).
  std::optional<std::string> method;
  std::optional<double> voxelSize, particleRadius, searchRadius, adaptivity, slabThickness;
  std::optional<int> smoothingPasses;
  bool quiet = false;
};

/// Reads the snapshot, reconstructs, writes the mesh (and grid). Throws InputError / SurfaceInputError /
/// std::invalid_argument on bad input. Returns the exit code.
int runSurfaceCommand(const SurfaceOptions& options);

}  // namespace mpscave::app
