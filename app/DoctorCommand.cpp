#include "DoctorCommand.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "MpscaveVersion.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/Window.hpp"
#include "mpscave/vr/DTrack.hpp"

namespace mpscave::app {
namespace {

void report(bool ok, const char* what, const std::string& detail) {
  std::printf("%-10s %-4s %s\n", what, ok ? "ok" : "no", detail.c_str());
}

/// The OpenXR runtime the loader would take: XR_RUNTIME_JSON, else the active_runtime.json files of the
/// OpenXR specification's search path (user, then system).
std::string openXrRuntime() {
  if (const char* env = std::getenv("XR_RUNTIME_JSON"); env && *env) return env;
  std::vector<std::string> candidates;
  if (const char* config = std::getenv("XDG_CONFIG_HOME"); config && *config)
    candidates.push_back(std::string(config) + "/openxr/1/active_runtime.json");
  else if (const char* home = std::getenv("HOME"); home && *home)
    candidates.push_back(std::string(home) + "/.config/openxr/1/active_runtime.json");
  candidates.push_back("/etc/xdg/openxr/1/active_runtime.json");
  for (const std::string& c : candidates)
    if (std::filesystem::exists(c)) return c;
  return {};
}

/// Whether the DTrack port is free to listen on (UDP, any address); the error otherwise.
std::string portProblem(int port) {
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  if (s < 0) return std::string("no socket: ") + std::strerror(errno);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  std::string problem;
  if (bind(s, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) problem = std::strerror(errno);
  close(s);
  return problem;
}

}  // namespace

std::string versionText() {
  std::string text = std::string("mpscave ") + MPSCAVE_VERSION + " (commit " + MPSCAVE_COMMIT + ", " +
                     MPSCAVE_BUILD_TYPE + " build)\n";
  text += "  EGL: off-screen rendering through libepoxy (surfaceless or device platform)\n";
#ifdef MPSCAVE_HAVE_OPENXR
  text += "  OpenXR: built with the loader (HMDs through a runtime: Monado, SteamVR)\n";
#else
  text += "  OpenXR: not built (install Debian's libopenxr-dev and build again)\n";
#endif
  text += "  MPI: not built (CAVE clusters over MPI are not built yet)";
  return text;
}

int runDoctorCommand() {
  std::printf("%s\n\n", versionText().c_str());
  // Off-screen rendering: what every command that draws needs.
  bool egl = false;
  try {
    const auto context = render::EglContext::create();
    const std::string d = context->description();
    const bool software = d.find("llvmpipe") != std::string::npos || d.find("softpipe") != std::string::npos;
    report(true, "EGL", d + (software ? " (Mesa's software renderer, on the CPU: a GPU draws faster)" : ""));
    egl = true;
  } catch (const render::GraphicsUnavailable& e) {
    report(false, "EGL",
           std::string(e.what()) + " (nothing can be drawn: install Mesa's libegl1 and libgl1-mesa-dri)");
  }
  // Windows: an X display.
  std::string why;
  const bool windows = render::Window::available(why);
  report(windows, "windows",
         windows ? std::string("X display ") + std::getenv("DISPLAY") + " (--window works)"
                 : why + " (--window needs one; off-screen output works without)");
  // HMDs.
#ifdef MPSCAVE_HAVE_OPENXR
  const std::string runtime = openXrRuntime();
  report(!runtime.empty(), "OpenXR",
         runtime.empty()
             ? "no runtime configured (set XR_RUNTIME_JSON, or install and start Monado or SteamVR)"
             : "runtime " + runtime);
#else
  report(false, "OpenXR", "not built (install Debian's libopenxr-dev and build again)");
#endif
  // The tracker: DTrack sends UDP to this machine's port.
  const int port = vr::DTrackSettings{}.port;
  const std::string problem = portProblem(port);
  report(problem.empty(), "DTrack",
         problem.empty() ? "UDP port " + std::to_string(port) + " is free to listen on (--tracking dtrack)"
                         : "UDP port " + std::to_string(port) + ": " + problem +
                               " (another program listens there; --tracking dtrack:PORT takes another)");
  std::printf("\n%s\n",
              egl ? "off-screen rendering works: scripts/demo, simulate, render, run --offscreen, bake, play"
                  : "no usable graphics: only simulate and bake work (exit code 3)");
  return egl ? 0 : 3;
}

}  // namespace mpscave::app
