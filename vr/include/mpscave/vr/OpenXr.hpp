#pragma once
// Live head-mounted display viewing through OpenXR (Khronos loader from Debian's libopenxr-dev, the
// user's runtime: Monado, SteamVR, ...). vr/openxr/OpenXrSession.cpp is the only file that includes
// OpenXR headers; this one hands out the project's own types only.
//
// The application's EGL context is given to the runtime (XR_KHR_opengl_enable with XR_MNDX_egl_enable),
// or for runtimes without the EGL binding (SteamVR) a GLX context on the X display (the Xlib binding);
// the session follows the specification's lifecycle (ready -> begin, stopping -> end, loss pending ->
// a new session, exiting -> done); frames are timed by xrWaitFrame, views located for the predicted
// display time in the stage space (local where there is none) and drawn through the project's one
// projection path (hmdEyeView from the pose and XrFovf), one sRGB swapchain per eye.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "mpscave/vr/Pose.hpp"
#include "mpscave/vr/Projection.hpp"

namespace mpscave::vr {

/// No runtime, or one that refused: the message names the call and the OpenXR result and says what to
/// do instead (the off-screen HMD display). The binary turns it into exit code 3.
class OpenXrUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The application's GL context, current on the calling thread: EGL (render::EglContext::nativeHandles) or
/// GLX (render::GlxContext::nativeHandles).
struct OpenXrGraphics {
  bool egl = true;
  // EGL
  void* display = nullptr;
  void* config = nullptr;
  void* context = nullptr;
  void (*(*getProcAddress)(const char*))() = nullptr;
  // GLX
  void* xDisplay = nullptr;
  std::uint32_t visualId = 0;
  void* glxFBConfig = nullptr;
  unsigned long glxDrawable = 0;
  void* glxContext = nullptr;
};

struct OpenXrSettings {
  std::string applicationName = "mpscave";
  bool preferStage = true;  ///< the stage space (the water's floor at the user's floor) when the runtime has it
  double pixelScale = 1.0;  ///< of the runtime's recommended image size per eye
};

/// One eye's image to draw this frame: a GL texture of the swapchain, and where the eye is.
struct OpenXrEye {
  Pose pose;  ///< in the reference space (tracker space: m, y up, -z ahead)
  FovAngles fov;
  std::uint32_t texture = 0;
  int width = 0, height = 0;
};

struct OpenXrFrame {
  bool shouldRender = false;  ///< draw the eyes (else submit the frame without layers)
  std::int64_t displayTime = 0;  ///< predicted, ns of the runtime's clock
  std::array<OpenXrEye, 2> eyes;  ///< left, right
};

/// The controllers, through the action system (bindings suggested for the simple controller and the
/// Touch, Index, Vive and Windows Mixed Reality controllers).
struct OpenXrControls {
  Eigen::Vector2f move = Eigen::Vector2f::Zero();  ///< x right, y forward, -1..1 (left stick or pad)
  float turn = 0.0f;                               ///< -1..1, positive to the right (right stick x)
  bool restart = false;                            ///< pressed since the last frame
  bool pause = false;                              ///< pressed since the last frame (toggles)
};

class OpenXrSession {
 public:
  /// Creates the instance and finds the HMD system. Throws OpenXrUnavailable.
  explicit OpenXrSession(const OpenXrSettings& settings);
  /// The runtime takes an EGL context (XR_MNDX_egl_enable); else it needs GLX.
  bool takesEgl() const;
  /// Creates the session on the application's context. Throws OpenXrUnavailable.
  void start(const OpenXrGraphics& graphics);
  ~OpenXrSession();
  OpenXrSession(const OpenXrSession&) = delete;
  OpenXrSession& operator=(const OpenXrSession&) = delete;

  /// Handles the runtime's events and the session's lifecycle. False once the application should end
  /// (the user quit from the runtime, the instance was lost, or requestExit() completed).
  bool update();
  /// The session runs (between xrBeginSession and xrEndSession): frames are to be waited for.
  bool running() const;
  /// xrWaitFrame, xrBeginFrame, and when the runtime asks for it xrLocateViews and the two images.
  OpenXrFrame beginFrame();
  /// Releases the images and submits the frame: one projection layer with both eyes when they were drawn.
  void endFrame(const OpenXrFrame& frame);
  OpenXrControls controls();
  /// Asks the runtime to end the session (update() returns false once it has).
  void requestExit();

  std::string stateName() const;  ///< the session state, e.g. "focused"
  std::string spaceName() const;  ///< "stage" or "local"
  std::string runtimeName() const;
  int sessionsCreated() const;    ///< 1, or more after session losses

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mpscave::vr
