// mpscave: parse the command line, run the command, turn errors into exit codes.
//   0 success, 1 unexpected error, 2 bad input (scene file, arguments), 3 no usable graphics (EGL),
//   4 simulation failure, 128 + signal (130, 143) a long command ended by SIGINT or SIGTERM.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include "CacheCommands.hpp"
#include "DoctorCommand.hpp"
#include "Interrupt.hpp"
#include "RenderCommand.hpp"
#include "RunCommand.hpp"
#include "SimulateCommand.hpp"
#include "SurfaceCommand.hpp"
#include "VrCommands.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/vr/Display.hpp"
#include "mpscave/vr/Errors.hpp"
#include "mpscave/vr/OpenXr.hpp"

namespace {

/// A number bounded below, with a message that says the bound (CLI11's NonNegativeNumber and
/// PositiveNumber print the largest double as the range's upper end).
CLI::Validator lowerBound(double bound, bool inclusive) {
  const std::string expected =
      std::string(inclusive ? "at least " : "greater than ") + CLI::detail::to_string(bound);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value)) return "expected a number " + expected + ", got " + text;
        if (inclusive ? value >= bound : value > bound) return {};
        return "must be " + expected + ", got " + text;
      },
      inclusive ? "NUMBER>=" + CLI::detail::to_string(bound) : "NUMBER>" + CLI::detail::to_string(bound));
}
const CLI::Validator kNonNegative = lowerBound(0.0, true);
const CLI::Validator kPositive = lowerBound(0.0, false);

/// The options of rendering through a display, shared by `render` and `play`.
void addDisplayOptions(CLI::App* c, mpscave::app::RenderOptions& o) {
  c->add_flag(
      "--no-shadows", o.noShadows,
      "No shadow map (on a software renderer most of a small view's time, taken from the simulation's "
      "cores in a live run)");
  c->add_option("--shadow-size", o.shadowSize,
                "Shadow map texels a side (default: 2048 scaled with --pixel-scale, at least 512)")
      ->check(CLI::Range(16, 16384));
  c->add_option("--display", o.display,
                  "Display file (assets/displays/*.json or a ParaView .pvx): per-wall, per-eye images and the "
                  "unfolded CAVE");
  c->add_option("--tracking", o.tracking,
                  "Head tracking: fixed, fixed:X,Y,Z[,YAW], dtrack[:PORT], replay:LOG.csv, or a path/tracking "
                  "file (.json, .csv)");
  c->add_option("--record", o.record, "Record the tracking samples to this log (replay:LOG plays it)");
  c->add_option("--frames", o.frames,
                  "Frames to render through the display (default 1; with --window: until closed)")
      ->check(CLI::Range(1, 10000000));
  c->add_flag("--window", o.window,
                "Show each screen in a desktop window (needs an X display; Xvfb works): WASD move, Q/E turn, "
                "arrow keys move the head");
  c->add_option("--fps", o.fps, "Frame rate for the tracking clock")->check(CLI::Range(1.0, 1000.0));
  c->add_option("--viewer", o.viewer, "Where the viewer stands (tracker origin) x,y,z (m)")->delimiter(',');
  c->add_option("--look-at", o.lookAt, "A point the viewer faces x,y,z (m)")->delimiter(',');
  c->add_option("--stereo", o.stereo, "Override every screen's stereo mode")
      ->check(CLI::IsMember(mpscave::vr::stereoModeWords()));
  c->add_flag("--swap-eyes", o.swapEyes, "Swap the left and right eye images");
  c->add_option("--eye-separation", o.eyeSeparation, "Eye separation, m")->check(CLI::Range(0.0, 0.5));
  c->add_option("--pixel-scale", o.pixelScale, "Scale every screen's pixel size (e.g. 0.25 for quick checks)")
      ->check(CLI::Range(0.001, 4.0));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mpscave: stand inside water scenes simulated live with MPS"};
  app.require_subcommand(1);

  mpscave::app::SimulateOptions simulate;
  CLI::App* sim = app.add_subcommand("simulate", "Run a scene and write ParaView output and diagnostics");
  sim->add_option("scene", simulate.scene, "Scene file (JSON)")->required();
  sim->add_option("--out", simulate.out, "Output folder")->required();
  sim->add_option("--until", simulate.until, "Stop at this simulated time (s) instead of the scene's end")
      ->check(kNonNegative);
  sim->add_option("--threads", simulate.threads, "Worker threads (default: all cores)")->check(kPositive);
  sim->add_flag("--quiet", simulate.quiet, "No progress display");
  sim->add_flag("--surface", simulate.surface,
                "Also write the water surface of every output as surface_NNNNN.ply (scene's /water_surface)");

  mpscave::app::SurfaceOptions surface;
  CLI::App* surf = app.add_subcommand("surface", "Build the water surface of a particle snapshot (.vtu)");
  surf->add_option("snapshot", surface.snapshot, "Particle file written by simulate (.vtu)")->required();
  surf->add_option("--out", surface.out, "Mesh file: .ply or .obj")->required();
  surf->add_option("--vdb", surface.vdb, "Also write the level set as .vdb (Houdini, Blender)");
  surf->add_option("--scene", surface.scene, "Take the settings from this scene's /water_surface section");
  surf->add_option("--method", surface.method, "smooth (default) or spheres")
      ->check(CLI::IsMember({"smooth", "spheres"}));
  surf->add_option("--voxel-size", surface.voxelSize, "Voxel edge, l0")->check(kPositive);
  surf->add_option("--radius", surface.particleRadius, "Particle radius, l0")->check(kPositive);
  surf->add_option("--search-radius", surface.searchRadius, "Smooth: kernel reach, l0")->check(kPositive);
  surf->add_option("--passes", surface.smoothingPasses, "Smoothing passes")->check(CLI::Range(0, 50));
  surf->add_option("--adaptivity", surface.adaptivity, "Mesh adaptivity 0..1")->check(CLI::Range(0.0, 1.0));
  surf->add_option("--thickness", surface.slabThickness, "2D: slab thickness, m")->check(kPositive);
  surf->add_flag("--quiet", surface.quiet, "No summary line");

  mpscave::app::RenderOptions render;
  CLI::App* ren = app.add_subcommand(
      "render", "Render a mesh or a snapshot off-screen: one camera to a PNG, or through a display (--display) to a folder");
  ren->add_option("--mesh", render.mesh, "Water mesh (.ply, .obj, ...)");
  ren->add_option("--snapshot", render.snapshot, "Particle file (.vtu): its water surface, or --particles");
  ren->add_option("--particles", render.particles,
                  "Show the snapshot's particles coloured by this field "
                  "(pressure, speed, type, number_density, surface)");
  ren->add_flag("--all-particles", render.allParticles, "Particle view: wall and dummy particles too");
  ren->add_option("--scene", render.scene,
                  "Scene file: its /water_surface settings build the surface, its meshes, tank floor and "
                  "obstacles are drawn (--static adds to them), its /viewer places the camera");
  ren->add_option("--static", render.statics, "Static scene meshes (OBJ, glTF, PLY, STL)");
  ren->add_option("--static-up", render.staticUp, "Up axis of the static mesh files: y (default) or z")
      ->check(CLI::IsMember({"y", "z"}));
  ren->add_option("--static-scale", render.staticScale, "Static mesh units in metres (0.001 for mm)")
      ->check(kPositive);
  ren->add_option("--out", render.out, "Image file (.png); with --display, a folder (optional with --window)");
  ren->add_option("--up", render.up,
                  "World up axis: y (2D slabs) or z; default from the snapshot, z for meshes")
      ->check(CLI::IsMember({"y", "z"}));
  ren->add_option("--eye", render.eye, "Camera position x,y,z (m); default: from the content")
      ->delimiter(',');
  ren->add_option("--target", render.target, "Point looked at x,y,z (m)")->delimiter(',');
  ren->add_option("--fov", render.fov, "Vertical field of view, degrees")->check(CLI::Range(5.0, 170.0));
  ren->add_option("--size", render.size, "WIDTHxHEIGHT (default 1280x1024)");
  ren->add_option("--samples", render.samples, "MSAA samples (1-4 on llvmpipe)")->check(CLI::Range(1, 16));
  ren->add_flag("--quiet", render.quiet, "No summary line");
  addDisplayOptions(ren, render);

  mpscave::app::DisplayOptions displayOptions;
  CLI::App* disp = app.add_subcommand("display", "Check a display file and print its screens and view frusta");
  disp->add_option("file", displayOptions.file, "Display file (.json or .pvx)")->required();
  disp->add_option("--head", displayOptions.head, "Head position x,y,z in tracker space (m)")->delimiter(',');

  mpscave::app::TrackingOptions trackingOptions;
  CLI::App* track = app.add_subcommand("tracking", "Watch a tracking source live and optionally record it");
  track->add_option("source", trackingOptions.spec, "fixed, dtrack[:PORT], replay:LOG.csv, or a .json/.csv file")
      ->required();
  track->add_option("--seconds", trackingOptions.seconds, "How long to watch")->check(CLI::Range(0.0, 86400.0));
  track->add_option("--rate", trackingOptions.rate, "Polls per second")->check(CLI::Range(1.0, 1000.0));
  track->add_option("--record", trackingOptions.record, "Write the samples to this log");
  track->add_flag("--quiet", trackingOptions.quiet, "No pose lines");

  mpscave::app::RunOptions runOptions;
  CLI::App* rn = app.add_subcommand(
      "run", "Run a scene live through a display (windows), or in lock step off-screen (--offscreen --out DIR)");
  rn->add_option("scene", runOptions.scene, "Scene file (JSON)")->required();
  rn->add_flag("--offscreen", runOptions.offscreen, "No windows: lock-step frames to --out (the same images every run)");
  rn->add_option("--out", runOptions.render.out, "Folder for the images and summary.json");
  rn->add_option("--threads", runOptions.threads, "Worker threads")->check(kPositive);
  rn->add_option("--samples", runOptions.render.samples, "MSAA samples")->check(CLI::Range(1, 16));
  rn->add_flag("--quiet", runOptions.render.quiet, "No summary lines");
  rn->add_flag("--loop", runOptions.render.loop,
               "At the scene's end start it again from t = 0, windows, session and tracker kept open (for "
               "installations); off-screen it needs --frames");
  addDisplayOptions(rn, runOptions.render);

  mpscave::app::BakeOptions bake;
  CLI::App* bk = app.add_subcommand("bake", "Run a scene and store its frames in a particle cache (for play)");
  bk->add_option("scene", bake.scene, "Scene file (JSON)")->required();
  bk->add_option("--out", bake.out, "Cache file to write")->required();
  bk->add_option("--until", bake.until, "Stop at this simulated time (s)")->check(kNonNegative);
  bk->add_flag("--meshes", bake.meshes, "Store the water surface of every frame too (play needs no reconstruction)");
  bk->add_option("--threads", bake.threads, "Worker threads")->check(kPositive);
  bk->add_flag("--quiet", bake.quiet, "No progress display");

  mpscave::app::PlayOptions play;
  CLI::App* pl = app.add_subcommand("play", "Show a baked cache through a display, off-screen or in a window");
  pl->add_option("cache", play.cache, "Cache written by bake")->required();
  pl->add_option("--speed", play.speed, "Window: simulated seconds per wall second")->check(CLI::Range(0.01, 100.0));
  pl->add_option("--out", play.render.out, "Folder for the off-screen images (optional with --window)");
  pl->add_flag("--quiet", play.render.quiet, "No summary lines");
  pl->add_option("--samples", play.render.samples, "MSAA samples")->check(CLI::Range(1, 16));
  addDisplayOptions(pl, play.render);

  CLI::App* params = app.add_subcommand("scene-params", "Print the scene file parameter table (Markdown)");
  CLI::App* doctor = app.add_subcommand(
      "doctor",
      "Check what this machine can run: off-screen rendering (EGL), windows (X), OpenXR, the DTrack port");
  app.set_version_flag("--version", mpscave::app::versionText());

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // MPSCAVE_PARSE_ONLY=1: the command line parsed, nothing run (scripts/check-doc-commands checks the
  // documentation's command lines with it).
  if (const char* only = std::getenv("MPSCAVE_PARSE_ONLY"); only && std::string(only) == "1") return 0;
  if (*sim || *ren || *rn || *bk || *pl || *track) mpscave::app::catchInterrupts();
  // A long command ended by SIGINT or SIGTERM (app/Interrupt.hpp) has closed its outputs and printed its
  // report; its exit code says it was interrupted.
  auto ended = [](int code) {
    if (code != 0 || !mpscave::app::interrupted()) return code;
    std::fprintf(stderr, "interrupted by %s: stopped as Escape stops; the outputs written are whole\n",
                 mpscave::app::interruptName());
    return mpscave::app::interruptedExitCode();
  };
  try {
    if (*sim) return mpscave::app::runSimulateCommand(simulate);
    if (*surf) return mpscave::app::runSurfaceCommand(surface);
    if (*ren) {
      if (render.window && ren->count("--frames") == 0) render.frames = 0;  // until the window is closed
      return ended(mpscave::app::runRenderCommand(render));
    }
    if (*rn) {
      if (rn->count("--frames") == 0) runOptions.render.frames = 0;  // the scene's end
      return ended(mpscave::app::runRunCommand(runOptions));
    }
    if (*bk) return ended(mpscave::app::runBakeCommand(bake));
    if (*pl) {
      play.render.frames = pl->count("--frames") ? play.render.frames : 0;  // default: every frame / until the end
      return ended(mpscave::app::runPlayCommand(play));
    }
    if (*disp) return mpscave::app::runDisplayCommand(displayOptions);
    if (*track) return ended(mpscave::app::runTrackingCommand(trackingOptions));
    if (*doctor) return mpscave::app::runDoctorCommand();
    if (*params) {
      std::fputs(mpscave::sim::sceneParameterTable().c_str(), stdout);
      return 0;
    }
  } catch (const mpscave::sim::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const mpscave::vr::ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const mpscave::render::SurfaceInputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const mpscave::render::MeshFileError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const mpscave::render::GraphicsUnavailable& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 3;
  } catch (const mpscave::vr::OpenXrUnavailable& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 3;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory: the scene or file is too large for this machine's memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
