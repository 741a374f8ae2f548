#include "VrCommands.hpp"

#include "Interrupt.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "mpscave/vr/Display.hpp"
#include "mpscave/vr/Tracking.hpp"

namespace mpscave::app {

namespace {
constexpr float kDegree = 3.14159265358979f / 180.0f;
}

int runDisplayCommand(const DisplayOptions& o) {
  const vr::Display d = vr::loadDisplay(o.file);
  vr::Pose head = vr::defaultHeadPose();
  if (!o.head.empty()) {
    if (o.head.size() != 3) throw std::invalid_argument("--head expects x,y,z");
    head.position = Eigen::Vector3d(o.head[0], o.head[1], o.head[2]).cast<float>();
  }
  const char* type = d.type == vr::DisplayType::Hmd       ? "hmd"
                     : d.type == vr::DisplayType::Desktop ? "desktop"
                     : d.type == vr::DisplayType::OpenXr  ? "openxr (the runtime gives the eyes)"
                                                          : "cave";
  std::printf("%s (%s): %s\n", d.name.c_str(), type, d.description.c_str());
  if (d.openxr) {
    std::printf("%s space preferred, %.2fx the runtime's image size, clip %.3g to %.3g m\n",
                d.openxr->preferStage ? "stage" : "local", d.openxr->pixelScale, d.near, d.far);
    return 0;
  }
  std::printf("eye separation %.3f m%s, clip %.3g to %.3g m\n", d.eyeSeparation, d.swapEyes ? " (eyes swapped)" : "",
              d.near, d.far);
  if (d.windowSize) std::printf("window %dx%d\n", d.windowSize->first, d.windowSize->second);
  for (const auto& s : d.screens) {
    std::printf("  %-10s %5dx%-5d %-16s", s.name.c_str(), s.width, s.height, vr::stereoModeName(s.stereo));
    if (s.corners) {
      const auto& c = *s.corners;
      std::printf(" %.3g x %.3g m, normal (%.2f, %.2f, %.2f)", (c.lowerRight - c.lowerLeft).norm(),
                  (c.upperLeft - c.lowerLeft).norm(), c.normal().x(), c.normal().y(), c.normal().z());
    }
    std::printf("\n");
  }
  const vr::DisplayViews views = vr::displayViews(d, head);
  std::printf("views from a head at (%.2f, %.2f, %.2f) m; frustum half-angles in degrees (left right down up):\n",
              head.position.x(), head.position.y(), head.position.z());
  for (const auto& v : views.views) {
    const auto& t = v.view.tangents;
    std::printf("  %-10s %-6s %7.1f %7.1f %7.1f %7.1f\n", d.screens[static_cast<std::size_t>(v.screen)].name.c_str(),
                vr::eyeName(v.eye), std::atan(t.left) / kDegree, std::atan(t.right) / kDegree,
                std::atan(t.down) / kDegree, std::atan(t.up) / kDegree);
  }
  for (const auto& s : views.skipped)
    std::printf("  %-10s %-6s skipped: the eye is %.3f m %s the wall's plane\n",
                d.screens[static_cast<std::size_t>(s.screen)].name.c_str(), vr::eyeName(s.eye), std::abs(s.distance),
                s.distance < 0 ? "behind" : "in front of");
  return 0;
}

int runTrackingCommand(const TrackingOptions& o) {
  vr::TrackingSetup setup = vr::openTracking(o.spec);
  if (!o.record.empty()) setup.source = std::make_unique<vr::RecordingSource>(std::move(setup.source), o.record);
  vr::HeadGuard guard(setup.holdSeconds, setup.fallback,
                      [](const std::string& w) { std::fprintf(stderr, "warning: %s\n", w.c_str()); });
  std::fprintf(stderr, "%s for %.1f s at %.0f Hz\n", setup.source->description().c_str(), o.seconds, o.rate);
  const auto start = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration<double>(1.0 / o.rate);
  double lastPrint = -1.0;
  for (long n = 0;; ++n) {
    const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(n * period);
    std::this_thread::sleep_until(due);
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (t > o.seconds || interrupted()) break;
    const vr::TrackingSample s = setup.source->poll(t);
    const vr::Pose head = guard.head(s, t);
    if (!o.quiet && t - lastPrint >= 0.5) {
      lastPrint = t;
      const Eigen::Vector3f ahead = head.orientation * Eigen::Vector3f(0, 0, -1);
      std::printf("%7.2f s  head %-8s (%6.3f, %6.3f, %6.3f) m looking (%5.2f, %5.2f, %5.2f)", t,
                  guard.state() == vr::HeadGuard::State::Tracked ? "tracked"
                  : guard.state() == vr::HeadGuard::State::Held  ? "held"
                                                                 : "default",
                  head.position.x(), head.position.y(), head.position.z(), ahead.x(), ahead.y(), ahead.z());
      if (s.wand)
        std::printf("  wand buttons 0x%x joystick (%.2f, %.2f)", s.wand->buttons, s.wand->joystick.x(),
                    s.wand->joystick.y());
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  const vr::TrackingStats st = setup.source->stats();
  std::fprintf(stderr, "received %llu, used %llu, dropped %llu (garbage %llu, truncated %llu, oversized %llu, absurd %llu)%s%s\n",
               static_cast<unsigned long long>(st.received), static_cast<unsigned long long>(st.used),
               static_cast<unsigned long long>(st.dropped()), static_cast<unsigned long long>(st.garbage),
               static_cast<unsigned long long>(st.truncated), static_cast<unsigned long long>(st.oversized),
               static_cast<unsigned long long>(st.absurd), st.lastProblem.empty() ? "" : "; last: ",
               st.lastProblem.c_str());
  return 0;
}

}  // namespace mpscave::app
