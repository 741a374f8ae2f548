#pragma once
// `mpscave render`: one frame from a mesh or a particle snapshot and a camera, written as PNG.

#include <optional>
#include <string>
#include <vector>

namespace mpscave::app {

struct RenderOptions {
  std::string mesh;           ///< water mesh (.ply from mpscave, or anything assimp reads)
  std::string snapshot;       ///< .vtu: its water surface is built (or its particles shown, see particles)
  std::string particles;      ///< field for the particle view: pressure, speed, type, number_density, surface
  bool allParticles = false;  ///< particle view: walls and dummies too (default: fluid only)
  std::string scene;          ///< optional scene file: /water_surface settings for a snapshot
  std::vector<std::string> statics;  ///< static meshes (assimp), y-up files unless staticUp is "z"
  std::string staticUp = "y";
  double staticScale = 1.0;
  std::string up;                   ///< "y" or "z"; default: y for 2D snapshots, z otherwise
  std::string out;                  ///< .png
  std::vector<double> eye, target;  ///< m; default: from the content's bounds
  double fov = 50.0;                ///< degrees, vertical
  std::string size = "1280x1024";
  int samples = 4;
  bool quiet = false;
};

/// Returns the exit code; throws InputError / std::invalid_argument on bad input, GraphicsUnavailable
/// when no EGL context can be made (main turns that into exit code 3).
int runRenderCommand(const RenderOptions& options);

}  // namespace mpscave::app
