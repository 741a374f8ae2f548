#include "RenderCommand.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <limits>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "Interrupt.hpp"
#include "SceneGeometry.hpp"
#include "SurfaceCommand.hpp"
#include "mpscave/render/Camera.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/MeshImport.hpp"
#include "mpscave/render/Renderer.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/render/Window.hpp"
#include "mpscave/sim/ParticleOutput.hpp"
#include "mpscave/vr/Display.hpp"
#include "mpscave/vr/Navigation.hpp"
#include "mpscave/vr/Offscreen.hpp"
#include "mpscave/vr/OpenXr.hpp"
#include "mpscave/vr/Tracking.hpp"

namespace mpscave::app {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

Eigen::Vector3f vector3(const std::vector<double>& v, const char* option) {
  if (v.size() != 3) throw std::invalid_argument(std::string(option) + " expects x,y,z");
  return Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
}

/// What is drawn, loaded before any GPU work so that bad input is reported first.
struct Content {
  render::TriangleMesh water;
  std::optional<sim::Snapshot> snapshot;
  std::optional<sim::Scene> scene;
  std::optional<sim::Viewer> viewer;  ///< the scene's or the cache's /viewer
  std::vector<render::SceneMesh> statics;
  bool planar = false;  ///< y up (2D slabs) instead of z up
  Eigen::AlignedBox3f box;
  Eigen::Vector3f up() const { return planar ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitZ(); }
  Eigen::Vector3f centre() const { return box.center(); }
  float radius() const { return std::max(0.5f * box.diagonal().norm(), 0.05f); }
  float floor() const { return box.min()[planar ? 1 : 2]; }
};

Content loadContent(const RenderOptions& o) {
  if (o.mesh.empty() == o.snapshot.empty()) throw std::invalid_argument("give one of --mesh and --snapshot");
  Content c;
  if (!o.scene.empty()) {
    c.scene = sim::loadScene(o.scene);
    c.viewer = c.scene->viewer;
  }
  if (!o.mesh.empty()) {
    c.water = render::hasSuffix(o.mesh, ".ply") ? render::readPly(o.mesh)
                                                : render::importMesh(o.mesh, {1.0, render::UpAxis::Z}).mesh;
  } else {
    c.snapshot = sim::readVtu(o.snapshot);
    c.planar = c.snapshot->dimension == 2;
    if (o.particles.empty()) {
      const render::SurfaceSettings s = c.scene ? surfaceSettingsFor(c.scene->waterSurface) : render::SurfaceSettings{};
      render::SurfaceReconstructor reconstructor(s);
      c.water = reconstructFrom(reconstructor, *c.snapshot, o.snapshot).mesh;
    }
  }
  if (c.scene) {
    // The scene's meshes, tank floor and obstacles, drawn as `run` and `play` draw them, in its up axis;
    // --static adds to them.
    if (!c.snapshot) c.planar = c.scene->dimension == 2;
    c.statics = sceneStatics(*c.scene);
  }
  if (!o.up.empty()) c.planar = o.up == "y";  // y up: the 2D slabs' convention
  for (const auto& path : o.statics) {
    render::ImportOptions io;
    io.scale = o.staticScale;
    io.fileUp = o.staticUp == "z" ? render::UpAxis::Z : render::UpAxis::Y;
    io.sceneUp = c.planar ? render::UpAxis::Y : render::UpAxis::Z;
    c.statics.push_back(render::importMesh(path, io));
  }
  // The content's bounds place the ground and the default camera.
  for (const auto& p : c.water.positions) c.box.extend(p);
  if (c.snapshot && !o.particles.empty())
    for (std::size_t i = 0; i < c.snapshot->size(); ++i)
      if (o.allParticles || c.snapshot->types[i] == sim::ParticleType::Fluid) c.box.extend(c.snapshot->positions[i]);
  for (const auto& m : c.statics)
    for (const auto& p : m.mesh.positions) c.box.extend(p);
  if (c.box.isEmpty()) c.box.extend(Eigen::Vector3f::Zero());
  return c;
}

render::RenderSettings settingsFor(const Content& c, const RenderOptions& o) {
  render::RenderSettings s;
  s.up = c.up();
  s.samples = o.samples;
  s.shadows = !o.noShadows;
  s.shadowMapSize = o.shadowSize > 0 ? o.shadowSize : render::shadowMapSizeFor(o.pixelScale);
  s.groundOrigin = c.centre();
  s.groundOrigin[c.planar ? 1 : 2] = c.floor();
  s.checkerSize = std::pow(10.0f, std::round(std::log10(c.radius() / 4.0f)));
  return s;
}

void fillRenderer(render::Renderer& renderer, const Content& c, const RenderOptions& o) {
  if (!c.water.empty()) renderer.setWater(c.water);
  renderer.setSceneMeshes(c.statics);
  if (c.snapshot && !o.particles.empty()) {
    render::ParticleColouring colouring;
    colouring.field = o.particles;
    colouring.fluidOnly = !o.allParticles;
    renderer.setParticles(*c.snapshot, colouring);
  }
}

/// The viewer's start: --viewer/--look-at, else the scene's /viewer, else on the floor in front of
/// the content (its near side 1.5 m ahead: at a cube CAVE's front wall, inside an HMD's view), facing it.
vr::Navigation startNavigation(const Content& c, const RenderOptions& o) {
  const vr::WorldUp up = c.planar ? vr::WorldUp::Y : vr::WorldUp::Z;
  std::optional<Eigen::Vector3f> position, target;
  if (!o.viewer.empty()) position = vector3(o.viewer, "--viewer");
  if (!o.lookAt.empty()) target = vector3(o.lookAt, "--look-at");
  if (!position && c.viewer && c.viewer->position) {
    position = c.viewer->position->cast<float>();
    if (c.viewer->lookAt) target = c.viewer->lookAt->cast<float>();
  }
  if (!target) target = c.centre();
  if (!position) {
    Eigen::Vector3f p = c.centre();
    if (c.planar)
      p.z() += c.radius() + 1.5f;
    else
      p.y() -= c.radius() + 1.5f;
    p[c.planar ? 1 : 2] = c.floor();
    position = p;
  }
  return vr::Navigation::lookingAt(*position, *target, up);
}

int renderOneView(const Content& c, const RenderOptions& o) {
  if (!render::hasSuffix(o.out, ".png"))
    throw std::invalid_argument("--out " + o.out + ": expected a .png file name (or give --display and a folder)");
  int width = 0, height = 0;
  if (std::sscanf(o.size.c_str(), "%dx%d", &width, &height) != 2 || width < 8 || height < 8 || width > 16384 ||
      height > 16384)
    throw std::invalid_argument("--size " + o.size + ": expected WIDTHxHEIGHT, e.g. 1280x1024");
  const Eigen::Vector3f centre = c.centre();
  const float radius = c.radius();
  Eigen::Vector3f eye, target = o.target.empty() ? centre : vector3(o.target, "--target");
  if (!o.eye.empty()) {
    eye = vector3(o.eye, "--eye");
  } else {  // 30 degrees above, from the front-right
    const float d = 1.1f * radius / std::tan(0.5f * static_cast<float>(o.fov) * 3.14159265f / 180.0f);
    eye = c.planar ? Eigen::Vector3f(centre + d * Eigen::Vector3f(0.35f, 0.5f, 0.79f).normalized())
                   : Eigen::Vector3f(centre + d * Eigen::Vector3f(0.55f, -0.7f, 0.45f).normalized());
  }
  const auto started = Clock::now();
  auto context = render::EglContext::create();
  render::Renderer renderer(*context, settingsFor(c, o));
  fillRenderer(renderer, c, o);
  render::View v;
  v.view = render::lookAt(eye, target, c.up());
  v.projection = render::projectionFromTangents(
      render::symmetricTangents(static_cast<float>(o.fov) * 3.14159265f / 180.0f, static_cast<float>(width) / height),
      0.01f * radius, 100.0f * radius);
  v.viewport = {0, 0, width, height};
  const render::Image image = renderer.renderFrame({v}, {{width, height}}).front();
  render::writePng(image, o.out);
  if (!o.quiet) {
    std::fprintf(stderr, "%s: %dx%d, %zu water triangles%s in %.0f ms on %s\n", o.out.c_str(), width, height,
                 c.water.triangleCount(), o.particles.empty() ? "" : (", particles by " + o.particles).c_str(),
                 msSince(started), context->description().c_str());
    if (!o.particles.empty()) {
      const auto [lo, hi] = renderer.particleRange();
      std::fprintf(stderr, "colour legend: %s from %g to %g\n", o.particles.c_str(), lo, hi);
    }
  }
  return 0;
}

nlohmann::json poseJson(const vr::Pose& p) {
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}},
          {"orientation_wxyz", {p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z()}}};
}

/// One window per screen, at the screen's place, sized for what its stereo mode shows.
std::vector<std::unique_ptr<render::Window>> openWindows(const vr::Display& display) {
  std::vector<std::unique_ptr<render::Window>> windows;
  for (const auto& s : display.screens) {
    render::WindowOptions w;
    w.title = "mpscave: " + display.name + " " + s.name;
    w.width = s.width * (s.stereo == vr::StereoMode::Separate || s.stereo == vr::StereoMode::SideBySide ? 2 : 1);
    w.height = s.height * (s.stereo == vr::StereoMode::TopBottom ? 2 : 1);
    if (display.windowSize) std::tie(w.width, w.height) = *display.windowSize;
    if (s.window) {
      w.positioned = true;
      w.x = s.window->x;
      w.y = s.window->y;
      w.monitor = s.window->screen;
      w.fullscreen = s.window->fullscreen;
    }
    w.quadBuffer = s.stereo == vr::StereoMode::FrameSequential;
    windows.push_back(render::Window::open(w));
  }
  return windows;
}

/// The last water frame not after time `at` (s of the frames' own clock).
std::size_t waterFrameAt(const WaterFrames& water, double at) {
  std::size_t k = 0;
  while (k + 1 < water.count() && water.time(k + 1) <= at) ++k;
  return k;
}

int renderThroughDisplay(const Content& c, const RenderOptions& o, vr::Display display, WaterFrames* water = nullptr,
                         double speed = 1.0) {
  if (display.type == vr::DisplayType::OpenXr)
    throw std::invalid_argument(o.display + ": an OpenXR display shows a live run (mpscave run SCENE --display " +
                                o.display + "); for images of the HMD's views use --display assets/displays/hmd.json");
  if (!o.stereo.empty()) vr::setStereoMode(display, *vr::parseStereoMode(o.stereo));
  if (o.swapEyes) display.swapEyes = true;
  if (o.eyeSeparation) display.eyeSeparation = static_cast<float>(*o.eyeSeparation);
  for (auto& s : display.screens) {
    s.width = std::max(8, static_cast<int>(std::lround(s.width * o.pixelScale)));
    s.height = std::max(8, static_cast<int>(std::lround(s.height * o.pixelScale)));
  }
  vr::TrackingSetup tracking = vr::openTracking(o.tracking);
  if (!o.record.empty())
    tracking.source = std::make_unique<vr::RecordingSource>(std::move(tracking.source), o.record);
  auto warn = [&](const std::string& text) { std::fprintf(stderr, "warning: %s\n", text.c_str()); };
  vr::HeadGuard guard(tracking.holdSeconds, tracking.fallback, warn);
  vr::Navigation navigation = startNavigation(c, o);

  auto context = render::EglContext::create();
  render::Renderer renderer(*context, settingsFor(c, o));
  fillRenderer(renderer, c, o);
  std::optional<vr::OffscreenWriter> writer;
  if (!o.out.empty()) writer.emplace(display, o.out);
  std::vector<std::unique_ptr<render::Window>> windows;
  if (o.window) windows = openWindows(display);
  if (!o.quiet) {
    std::fprintf(stderr, "%s: %zu screen(s), %s; tracking: %s; %s\n", display.name.c_str(), display.screens.size(),
                 display.type == vr::DisplayType::Hmd ? "HMD" : display.type == vr::DisplayType::Desktop ? "desktop" : "CAVE",
                 tracking.source->description().c_str(), context->description().c_str());
    for (std::size_t i = 0; i < windows.size(); ++i)
      std::fprintf(stderr, "window \"%s\": %dx%d, %s\n", display.screens[i].name.c_str(), windows[i]->size().first,
                   windows[i]->size().second, windows[i]->quadBuffered() ? "quad-buffered stereo" : "no quad-buffer");
    if (o.window)
      std::fprintf(stderr, "keys: W/S/A/D move, Q/E turn, arrow keys move the head, Escape quits; mouse: drag to turn, "
                           "wheel to move\n");
  }

  nlohmann::json frames = nlohmann::json::array();
  double renderMs = 0.0, latencySum = 0.0;
  std::size_t viewCount = 0, skippedCount = 0, files = 0;
  const auto started = Clock::now();
  Eigen::Vector3f headOffset = Eigen::Vector3f::Zero();  // the simulated head's keyboard offset
  if (water) water->start();  // the pipeline's threads start once drawing is ready
  double previous = 0.0;
  int frameLimit = o.frames > 0 ? o.frames : std::numeric_limits<int>::max();
  if (water && !o.window && o.frames <= 0) frameLimit = static_cast<int>(water->count());
  std::size_t shownWater = static_cast<std::size_t>(-1);
  // Kinematic bodies: their meshes about their centres, moved each frame to where the shown water's time
  // has them.
  const std::vector<sim::Body> bodies = water ? water->bodies() : std::vector<sim::Body>{};
  std::vector<render::SceneMesh> bodyMeshes, movedBodies;
  for (const sim::Body& b : bodies) bodyMeshes.push_back(bodyMesh(b));
  double waterTime = 0.0;
  for (int frame = 0; frame < frameLimit; ++frame) {
    if (interrupted()) break;  // as Escape
    // Windows run on the wall clock; off-screen frames on the frame clock (same command, same images).
    double t = o.window ? msSince(started) / 1000.0 : frame / o.fps;
    if (water && water->live()) {  // the newest mesh the pipeline made
      if (auto m = water->newest()) {
        renderer.setWater(*m);
        shownWater = shownWater + 1;
        waterTime = water->newestTime();
      } else if (water->ended()) {
        if (!o.loop) break;
        water->restart();  // the scene from t = 0; windows, session and tracker stay
      }
    } else if (water) {  // which water frame: lock-step off-screen, the clock's in a window
      std::size_t k = 0;
      if (!o.window) {
        if (static_cast<std::size_t>(frame) >= water->count() && !o.loop) break;
        k = static_cast<std::size_t>(frame) % water->count();
        if (k == 0 && frame > 0) {  // looping: the scene again from its start
          water->restart();
          shownWater = static_cast<std::size_t>(-1);
        }
        t = water->time(k) - water->time(0);
      } else {
        const double at = water->time(0) + speed * t;
        if (at > water->time(water->count() - 1) + 1e-9 && o.frames <= 0) break;  // played to the end
        k = waterFrameAt(*water, at);
      }
      if (k != shownWater) {
        renderer.setWater(water->mesh(k));
        shownWater = k;
      }
      waterTime = water->time(k);
    }
    if (!bodies.empty()) {
      movedBodies = bodyMeshes;
      const std::vector<Eigen::Vector3d> simulated = water->shownBodyCentres();
      for (std::size_t b = 0; b < bodies.size(); ++b) {
        const Eigen::Vector3f centre =
            (b < simulated.size() ? simulated[b] : bodies[b].centreAt(waterTime)).cast<float>();
        for (auto& p : movedBodies[b].mesh.positions) p += centre;
      }
      renderer.setMovingMeshes(movedBodies);
    }
    const double dt = frame > 0 ? t - previous : 0.0;
    previous = t;
    if (!windows.empty()) {
      const render::WindowKeys keys = windows.front()->poll();
      if (keys.close) break;
      const vr::NavigationSettings ns;
      navigation.move(keys.forward, keys.right, keys.turn, dt, ns);
      // The mouse: the wheel's metres and the drag's degrees as one step of the keyboard's rates.
      navigation.move(keys.wheelForward / ns.speed, 0.0f, keys.dragTurn / ns.turnRate, 1.0, ns);
      headOffset += Eigen::Vector3f(keys.headRight, 0.0f, -keys.headForward) * static_cast<float>(dt);
    }
    const auto poseTime = Clock::now();
    const vr::TrackingSample sample = tracking.source->poll(t);  // sampled just before the frame is drawn
    vr::Pose head = guard.head(sample, t);
    head.position += headOffset;
    if (sample.wand && frame > 0) navigation.fly(*sample.wand, head.position, dt, vr::NavigationSettings{});
    const vr::DisplayViews views = vr::displayViews(display, head);
    nlohmann::json skipped = nlohmann::json::array();
    for (const auto& s : views.skipped) {
      const std::string& wall = display.screens[static_cast<std::size_t>(s.screen)].name;
      std::fprintf(stderr, "frame %d: wall \"%s\", %s eye: the eye is %.3f m %s the wall's plane; the wall is skipped\n",
                   frame, wall.c_str(), vr::eyeName(s.eye), std::abs(s.distance), s.distance < 0 ? "behind" : "in front of");
      skipped.push_back({{"wall", wall}, {"eye", vr::eyeName(s.eye)}, {"distance_m", s.distance}});
    }
    const vr::FrameViews rv = vr::frameViews(display, views, navigation.trackerFromWorld());
    const auto drawStart = Clock::now();
    const std::vector<render::Image> images = renderer.renderFrame(rv.views, rv.targets);
    const double ms = msSince(drawStart);
    renderMs += ms;
    viewCount += rv.views.size();
    skippedCount += views.skipped.size();
    if (writer) files += writer->write(frame, views, images).size();
    for (std::size_t i = 0; i < windows.size(); ++i) {
      const vr::Screen& s = display.screens[i];
      const render::Image* eye[3] = {nullptr, nullptr, nullptr};  // left, right, centre
      for (std::size_t k = 0; k < views.views.size(); ++k)
        if (views.views[k].screen == static_cast<int>(i)) eye[static_cast<int>(views.views[k].eye)] = &images[k];
      if (!eye[0] && !eye[1] && !eye[2]) continue;  // skipped this frame: the window keeps its last image
      if (s.stereo == vr::StereoMode::FrameSequential && windows[i]->quadBuffered() && eye[0] && eye[1])
        windows[i]->showStereo(*eye[0], *eye[1]);
      else if ((s.stereo == vr::StereoMode::Mono && eye[2]) || (eye[0] && eye[1]))
        windows[i]->show(vr::windowImage(s.stereo, eye[0], eye[1], eye[2], frame));
    }
    const double latency = msSince(poseTime);
    latencySum += latency;
    frames.push_back({{"frame", frame},
                      {"time", t},
                      {"head", poseJson(head)},
                      {"head_state", vr::HeadGuard::stateName(guard.state())},
                      {"views", rv.views.size()},
                      {"skipped", skipped},
                      {"render_ms", ms},
                      {"pose_to_frame_ms", latency}});
    if (water) frames.back()["water_frame"] = shownWater;
    if (!o.quiet && (!o.window || frame % 60 == 0))
      std::fprintf(stderr, "frame %d%s: %zu views in %.0f ms\n", frame + 1,
                   o.frames > 0 ? ("/" + std::to_string(o.frames)).c_str() : "", rv.views.size(), ms);
  }
  const vr::TrackingStats stats = tracking.source->stats();
  const double perView = viewCount ? renderMs / static_cast<double>(viewCount) : 0.0;
  const double wallSeconds = msSince(started) / 1000.0;
  const double fps = wallSeconds > 0 ? static_cast<double>(frames.size()) / wallSeconds : 0.0;
  const double meanLatency = frames.empty() ? 0.0 : latencySum / static_cast<double>(frames.size());
  if (!o.out.empty()) {
    nlohmann::json summary = {
        {"display", display.name},
        {"display_file", o.display},
        {"screens", display.screens.size()},
        {"tracking", tracking.source->description()},
        {"tracking_stats",
         {{"received", stats.received}, {"used", stats.used}, {"garbage", stats.garbage}, {"truncated", stats.truncated},
          {"oversized", stats.oversized}, {"absurd", stats.absurd}}},
        {"frames", frames},
        {"files", files},
        {"render_ms_per_view", perView},
        {"skipped_views", skippedCount},
        {"wall_seconds", wallSeconds},
        {"frames_per_second", fps},
        {"pose_to_frame_ms", meanLatency},
        {"gpu", context->description()}};
    if (water) summary["pipeline"] = nlohmann::json::parse(water->report());
    if (interrupted()) summary["interrupted"] = interruptName();
    const std::string summaryPath = (std::filesystem::path(o.out) / "summary.json").string();
    std::ofstream(summaryPath) << summary.dump(2) << '\n';
    if (!o.quiet)
      std::fprintf(stderr, "%s: %zu files, %.0f ms per view, %.1f frames/s, pose to frame %.0f ms, %zu views skipped; summary in %s\n",
                   o.out.c_str(), files, perView, fps, meanLatency, skippedCount, summaryPath.c_str());
  } else if (!o.quiet) {
    std::fprintf(stderr, "%zu frames, %.0f ms per view, %.1f frames/s, pose to frame %.0f ms, %zu views skipped\n",
                 frames.size(), perView, fps, meanLatency, skippedCount);
  }
  if (water && !o.quiet && water->report() != "{}")
    std::fprintf(stderr, "pipeline: %s\n", water->report().c_str());
  return 0;
}

/// The live HMD: frames as the OpenXR runtime asks for them, each eye drawn through the one projection
/// path from the located pose and field of view and copied into its swapchain image.
int renderThroughOpenXr(const Content& c, const RenderOptions& o, const vr::Display& display, WaterFrames* water,
                        double speed) {
#ifndef MPSCAVE_HAVE_OPENXR
  (void)c;
  (void)o;
  (void)water;
  (void)speed;
  throw vr::OpenXrUnavailable(display.file + ": this mpscave was built without OpenXR (install Debian's "
                               "libopenxr-dev and build again); the off-screen HMD display shows the same views: "
                               "--display assets/displays/hmd.json --offscreen --out DIR");
#else
  vr::Navigation navigation = startNavigation(c, o);
  vr::OpenXrSettings xs;
  xs.preferStage = display.openxr->preferStage;
  xs.pixelScale = display.openxr->pixelScale * o.pixelScale;
  vr::OpenXrSession xr(xs);
  // The runtime's binding decides the context: EGL (Monado), else GLX on the X display (SteamVR).
  std::unique_ptr<render::GlContext> context;
  vr::OpenXrGraphics graphics;
  if (xr.takesEgl()) {
    auto egl = render::EglContext::create();
    const auto h = egl->nativeHandles();
    graphics.display = h.display;
    graphics.config = h.config;
    graphics.context = h.context;
    graphics.getProcAddress = h.getProcAddress;
    context = std::move(egl);
  } else {
    if (!std::getenv("DISPLAY"))
      throw vr::OpenXrUnavailable("the OpenXR runtime \"" + xr.runtimeName() +
                                  "\" has no EGL binding (XR_MNDX_egl_enable); its GLX binding needs an X display, "
                                  "and DISPLAY is unset: run from the desktop session the HMD's compositor runs in");
    auto glx = render::GlxContext::create();
    const auto h = glx->nativeHandles();
    graphics.egl = false;
    graphics.xDisplay = h.xDisplay;
    graphics.visualId = h.visualId;
    graphics.glxFBConfig = h.fbConfig;
    graphics.glxDrawable = h.drawable;
    graphics.glxContext = h.context;
    context = std::move(glx);
  }
  render::Renderer renderer(*context, settingsFor(c, o));
  fillRenderer(renderer, c, o);
  context->makeCurrent();
  xr.start(graphics);
  if (!o.quiet)
    std::fprintf(stderr, "openxr: runtime \"%s\", %s space; %s\ncontrollers: left stick moves, right stick turns, "
                 "B (or menu) restarts the scene, A pauses the simulation; quit from the runtime\n",
                 xr.runtimeName().c_str(), xr.spaceName().c_str(), context->description().c_str());
  if (water) water->start();
  nlohmann::json frames = nlohmann::json::array();
  const int limit = o.frames > 0 ? o.frames : std::numeric_limits<int>::max();
  int submitted = 0;
  bool exitAsked = false, paused = false;
  double renderMs = 0.0;
  std::size_t shownWater = static_cast<std::size_t>(-1);
  auto previous = Clock::now();
  const auto started = previous;
  while (!interrupted() && xr.update()) {
    if (!xr.running()) {  // idle or stopping: wait for the runtime
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    if (water && water->live()) {  // the pipeline's newest mesh
      if (auto m = water->newest()) {
        renderer.setWater(*m);
      } else if (water->ended() && !exitAsked) {
        if (o.loop) {
          water->restart();  // the scene again; the session stays
        } else {
          xr.requestExit();
          exitAsked = true;
        }
      }
    } else if (water) {  // a baked cache: its frame at the wall clock times --speed
      const double at = water->time(0) + speed * msSince(started) / 1000.0;
      if (at > water->time(water->count() - 1) + 1e-9 && o.frames <= 0 && !exitAsked) {
        xr.requestExit();
        exitAsked = true;
      }
      const std::size_t k = waterFrameAt(*water, at);
      if (k != shownWater) {
        renderer.setWater(water->mesh(k));
        shownWater = k;
      }
    }
    const vr::OpenXrControls controls = xr.controls();
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - previous).count();
    previous = now;
    navigation.move(controls.move.y(), controls.move.x(), controls.turn, dt, vr::NavigationSettings{});
    if (water && controls.pause) water->setPaused(paused = !paused);
    if (water && controls.restart) water->restart();
    vr::OpenXrFrame f = xr.beginFrame();
    double ms = 0.0;
    if (f.shouldRender) {
      std::vector<render::View> views;
      std::vector<render::TargetSize> targets;
      for (const vr::OpenXrEye& eye : f.eyes) {
        render::View v =
            vr::renderView(vr::hmdEyeView(eye.pose, eye.fov), navigation.trackerFromWorld(), display.near, display.far);
        v.viewport = {0, 0, eye.width, eye.height};
        v.target = static_cast<int>(targets.size());
        views.push_back(v);
        targets.push_back({eye.width, eye.height});
      }
      const auto drawStart = Clock::now();
      renderer.renderFrameInto(views, targets, {f.eyes[0].texture, f.eyes[1].texture});
      ms = msSince(drawStart);
      renderMs += ms;
    }
    xr.endFrame(f);
    nlohmann::json entry = {{"frame", submitted},
                            {"state", xr.stateName()},
                            {"session", xr.sessionsCreated()},
                            {"rendered", f.shouldRender},
                            {"display_time_ns", f.displayTime},
                            {"render_ms", ms}};
    if (f.shouldRender) entry["left_eye"] = poseJson(f.eyes[0].pose), entry["right_eye"] = poseJson(f.eyes[1].pose);
    frames.push_back(entry);
    if (++submitted >= limit && !exitAsked) {
      xr.requestExit();
      exitAsked = true;
    }
  }
  const double wallSeconds = msSince(started) / 1000.0;
  if (!o.out.empty()) {
    std::filesystem::create_directories(o.out);
    nlohmann::json summary = {{"display", display.name},
                              {"display_file", o.display},
                              {"runtime", xr.runtimeName()},
                              {"space", xr.spaceName()},
                              {"sessions", xr.sessionsCreated()},
                              {"frames", frames},
                              {"render_ms_per_frame", submitted ? renderMs / submitted : 0.0},
                              {"frames_per_second", wallSeconds > 0 ? submitted / wallSeconds : 0.0},
                              {"gpu", context->description()}};
    if (water) summary["pipeline"] = nlohmann::json::parse(water->report());
    std::ofstream(std::filesystem::path(o.out) / "summary.json") << summary.dump(2) << '\n';
  }
  if (!o.quiet)
    std::fprintf(stderr, "openxr: %d frames, %d session(s), %.1f frames/s; the session ended\n", submitted,
                 xr.sessionsCreated(), wallSeconds > 0 ? submitted / wallSeconds : 0.0);
  if (water && !o.quiet) std::fprintf(stderr, "pipeline: %s\n", water->report().c_str());
  return 0;
#endif
}

}  // namespace

int renderWaterFrames(const RenderOptions& o, WaterFrames& water, double speed) {
  if (water.count() == 0) throw std::invalid_argument("no frames to play");
  vr::Display display = vr::loadDisplay(o.display);
  const bool openxr = display.type == vr::DisplayType::OpenXr;  // the HMD shows it
  if (o.out.empty() && !o.window && !openxr) throw std::invalid_argument("give --out (a folder), --window, or both");
  if (render::hasSuffix(o.out, ".png")) throw std::invalid_argument("--out " + o.out + ": a folder");
  Content c;  // nothing to load: renderThroughDisplay reads the display and tracking before the GPU starts
  c.planar = water.planar();
  c.box = water.bounds();
  c.viewer = water.viewer();
  c.statics = water.statics();
  if (openxr) return renderThroughOpenXr(c, o, display, &water, speed);
  return renderThroughDisplay(c, o, std::move(display), &water, speed);
}

int runRenderCommand(const RenderOptions& o) {
  if (o.window && o.display.empty()) throw std::invalid_argument("--window shows a display: give --display too");
  if (o.out.empty() && !o.window) throw std::invalid_argument("--out is required (a .png, or a folder with --display)");
  std::optional<vr::Display> display;
  if (!o.display.empty()) {
    if (render::hasSuffix(o.out, ".png"))
      throw std::invalid_argument("--out " + o.out + ": with --display, --out is a folder");
    // Load everything that can be wrong before the GPU starts.
    display = vr::loadDisplay(o.display);
    vr::openTracking(o.tracking == "dtrack" || o.tracking.rfind("dtrack:", 0) == 0 ? "fixed" : o.tracking);
  }
  const Content content = loadContent(o);
  return o.display.empty() ? renderOneView(content, o) : renderThroughDisplay(content, o, std::move(*display));
}

}  // namespace mpscave::app
