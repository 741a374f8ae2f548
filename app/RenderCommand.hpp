#pragma once
// `mpscave render`: a mesh or a particle snapshot drawn off-screen, either from one camera into a PNG, or
// through a display configuration (CAVE walls, HMD eyes) with a tracked or scripted head into a folder of
// per-wall, per-eye images and unfolded CAVE pictures.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "mpscave/render/Renderer.hpp"
#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/Scene.hpp"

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
  std::string out;                  ///< .png; with --display a folder (optional with --window)
  std::vector<double> eye, target;  ///< m; default: from the content's bounds
  double fov = 50.0;                ///< degrees, vertical
  std::string size = "1280x1024";
  int samples = 4;
  bool noShadows = false;  ///< no shadow map (render::RenderSettings::shadows)
  int shadowSize = 0;      ///< shadow map texels a side; 0: render::shadowMapSizeFor(pixelScale)
  bool quiet = false;

  // Through a display (--display): --out is a folder.
  std::string display;               ///< display file (.json or .pvx)
  std::string tracking = "fixed";    ///< tracking specification (vr::openTracking)
  std::string record;                ///< write the tracking samples to this log (replay reads it back)
  int frames = 1;
  double fps = 30.0;
  std::vector<double> viewer, lookAt;  ///< the viewer's start; default: the scene's /viewer, else the content's
  std::string stereo;                  ///< override every screen's stereo mode
  bool swapEyes = false;
  std::optional<double> eyeSeparation;  ///< m
  double pixelScale = 1.0;              ///< scale every screen's pixel size (quick checks)
  bool window = false;                  ///< show each screen in a desktop window (X display); --out optional
  /// A live source's scene starts again from t = 0 at its end (windows, session and tracker stay open);
  /// off-screen, frame k shows frame k modulo the scene's frames, the scene restarted at each wrap.
  bool loop = false;
};

/// Water that changes from frame to frame while a display is rendered (`mpscave play`: a baked cache).
class WaterFrames {
 public:
  virtual ~WaterFrames() = default;
  virtual std::size_t count() const = 0;
  virtual double time(std::size_t frame) const = 0;  ///< s, increasing
  virtual render::TriangleMesh mesh(std::size_t frame) = 0;
  virtual Eigen::AlignedBox3f bounds() const = 0;  ///< of everything (tank included): ground, default viewer
  virtual bool planar() const = 0;                 ///< 2D slab, y up
  virtual std::optional<sim::Viewer> viewer() const = 0;
  /// Static meshes drawn with the water (furniture, buildings, the tank's floor).
  virtual std::vector<render::SceneMesh> statics() const { return {}; }
  /// The scene's kinematic bodies, drawn where their path has them at the water's time (3D scenes).
  virtual std::vector<sim::Body> bodies() const { return {}; }
  /// Called once the display is ready (context, shaders, windows), just before the first frame.
  virtual void start() {}
  /// Live sources (`mpscave run` in a window): frames come as they are made; the loop takes the newest.
  virtual bool live() const { return false; }
  /// Live: the newest mesh if one arrived since the last call.
  virtual std::optional<render::TriangleMesh> newest() { return std::nullopt; }
  /// Live: the simulated time of the mesh newest() returned last, s.
  virtual double newestTime() const { return 0.0; }
  /// The bodies' centres (m) where the simulation had them with the mesh returned last (mesh() or
  /// newest()), floating ones included; empty where the source keeps none (a cache: paths are used).
  virtual std::vector<Eigen::Vector3d> shownBodyCentres() const { return {}; }
  /// Live: nothing more will come.
  virtual bool ended() const { return false; }
  /// Live sources: hold the simulation (true) or let it go on (false); the clock skips the pause.
  virtual void setPaused(bool /*paused*/) {}
  /// Live sources: the scene from its start again.
  virtual void restart() {}
  /// JSON kept in summary.json as "pipeline" (timings of the source).
  virtual std::string report() const { return "{}"; }
};

/// Renders `frames` through `options.display`: off-screen frame k shows water frame k (lock-step, every
/// frame); in a window the water frame of the wall clock times `speed` (newest not after it), or for a
/// live source the newest mesh. Returns the exit code.
int renderWaterFrames(const RenderOptions& options, WaterFrames& frames, double speed);

/// Returns the exit code; throws InputError / std::invalid_argument on bad input, GraphicsUnavailable
/// when no EGL context can be made (main turns that into exit code 3).
int runRenderCommand(const RenderOptions& options);

}  // namespace mpscave::app
