// The OpenXR session (the only file that includes OpenXR headers): instance with XR_KHR_opengl_enable and
// XR_MNDX_egl_enable, the lifecycle of the specification (section "Session Lifecycle"), stage or local
// space, one sRGB swapchain per eye, frames from xrWaitFrame, views from xrLocateViews, controllers
// through one action set.

#include "mpscave/vr/OpenXr.hpp"  // first: Eigen before X11's macros (Success, None)

#include <EGL/egl.h>  // the bindings' types (XR_USE_PLATFORM_EGL, XR_USE_PLATFORM_XLIB); no EGL or GLX call
#include <GL/glx.h>
#include <X11/Xlib.h>
#define XR_USE_GRAPHICS_API_OPENGL
#define XR_USE_PLATFORM_EGL
#define XR_USE_PLATFORM_XLIB
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

namespace mpscave::vr {
namespace {

constexpr std::int64_t kGlSrgb8Alpha8 = 0x8C43;  // GL_SRGB8_ALPHA8
constexpr std::int64_t kGlRgba8 = 0x8058;        // GL_RGBA8

/// The result's name from the registry's table (no instance needed: also for a loader without a runtime).
std::string resultName(XrInstance, XrResult r) {
  switch (static_cast<int>(r)) {
#define MPSCAVE_RESULT_NAME(name, value) \
  case value:                            \
    return #name;
    XR_LIST_ENUM_XrResult(MPSCAVE_RESULT_NAME)
#undef MPSCAVE_RESULT_NAME
  }
  return "XrResult " + std::to_string(static_cast<int>(r));
}

const char* kAdvice =
    "; is an OpenXR runtime installed and active (Monado: monado-service running; SteamVR: set as the "
    "OpenXR runtime; or XR_RUNTIME_JSON naming its manifest)? Without an HMD, the off-screen HMD display "
    "shows the same views: --display assets/displays/hmd.json --offscreen --out DIR";

Pose poseOf(const XrPosef& p) {
  Pose out;
  out.position = Eigen::Vector3f(p.position.x, p.position.y, p.position.z);
  out.orientation = Eigen::Quaternionf(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z).normalized();
  return out;
}

const char* stateWord(XrSessionState s) {
  switch (s) {
    case XR_SESSION_STATE_IDLE: return "idle";
    case XR_SESSION_STATE_READY: return "ready";
    case XR_SESSION_STATE_SYNCHRONIZED: return "synchronized";
    case XR_SESSION_STATE_VISIBLE: return "visible";
    case XR_SESSION_STATE_FOCUSED: return "focused";
    case XR_SESSION_STATE_STOPPING: return "stopping";
    case XR_SESSION_STATE_LOSS_PENDING: return "loss pending";
    case XR_SESSION_STATE_EXITING: return "exiting";
    default: return "none";
  }
}

}  // namespace

struct OpenXrSession::Impl {
  OpenXrGraphics graphics;
  OpenXrSettings settings;
  XrInstance instance = XR_NULL_HANDLE;
  XrSystemId system = XR_NULL_SYSTEM_ID;
  XrSession session = XR_NULL_HANDLE;
  XrSpace space = XR_NULL_HANDLE;
  bool stage = false;
  XrSessionState state = XR_SESSION_STATE_UNKNOWN;
  bool running = false, exitRequested = false, ended = false, egl = false;
  int sessions = 0;
  std::string runtime;
  struct Eye {
    XrSwapchain swapchain = XR_NULL_HANDLE;
    std::vector<XrSwapchainImageOpenGLKHR> images;
    int width = 0, height = 0;
    bool acquired = false;
  };
  std::array<Eye, 2> eyes;
  std::array<XrView, 2> located{};
  // Controllers.
  XrActionSet actionSet = XR_NULL_HANDLE;
  XrAction move = XR_NULL_HANDLE, turn = XR_NULL_HANDLE, restart = XR_NULL_HANDLE, pause = XR_NULL_HANDLE;
  XrPath hands[2] = {XR_NULL_PATH, XR_NULL_PATH};

  void check(XrResult r, const char* call) const {
    if (XR_FAILED(r)) throw OpenXrUnavailable(std::string(call) + " failed: " + resultName(instance, r) + kAdvice);
  }
  XrPath path(const char* s) const {
    XrPath p = XR_NULL_PATH;
    check(xrStringToPath(instance, s, &p), "xrStringToPath");
    return p;
  }

  void createInstance() {
    std::uint32_t count = 0;
    XrResult r = xrEnumerateInstanceExtensionProperties(nullptr, 0, &count, nullptr);
    if (XR_FAILED(r))
      throw OpenXrUnavailable("no OpenXR runtime: xrEnumerateInstanceExtensionProperties failed: " +
                              resultName(XR_NULL_HANDLE, r) + kAdvice);
    std::vector<XrExtensionProperties> extensions(count, {XR_TYPE_EXTENSION_PROPERTIES, nullptr, {}, 0});
    check(xrEnumerateInstanceExtensionProperties(nullptr, count, &count, extensions.data()),
          "xrEnumerateInstanceExtensionProperties");
    auto has = [&](const char* name) {
      return std::any_of(extensions.begin(), extensions.end(),
                         [&](const XrExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
    };
    if (!has(XR_KHR_OPENGL_ENABLE_EXTENSION_NAME))
      throw OpenXrUnavailable(std::string("the OpenXR runtime lacks ") + XR_KHR_OPENGL_ENABLE_EXTENSION_NAME +
                              " (mpscave draws with OpenGL)" + kAdvice);
    egl = has(XR_MNDX_EGL_ENABLE_EXTENSION_NAME);  // else the Xlib (GLX) binding
    const char* enabled[] = {XR_KHR_OPENGL_ENABLE_EXTENSION_NAME, XR_MNDX_EGL_ENABLE_EXTENSION_NAME};
    XrInstanceCreateInfo info{XR_TYPE_INSTANCE_CREATE_INFO};
    std::snprintf(info.applicationInfo.applicationName, XR_MAX_APPLICATION_NAME_SIZE, "%s",
                  settings.applicationName.c_str());
    std::snprintf(info.applicationInfo.engineName, XR_MAX_ENGINE_NAME_SIZE, "mpscave");
    info.applicationInfo.apiVersion = XR_CURRENT_API_VERSION;
    info.enabledExtensionCount = egl ? 2 : 1;
    info.enabledExtensionNames = enabled;
    r = xrCreateInstance(&info, &instance);
    if (XR_FAILED(r)) {
      instance = XR_NULL_HANDLE;
      throw OpenXrUnavailable("xrCreateInstance failed: " + resultName(XR_NULL_HANDLE, r) + kAdvice);
    }
    XrInstanceProperties properties{XR_TYPE_INSTANCE_PROPERTIES};
    if (XR_SUCCEEDED(xrGetInstanceProperties(instance, &properties))) runtime = properties.runtimeName;
    XrSystemGetInfo hmd{XR_TYPE_SYSTEM_GET_INFO};
    hmd.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
    check(xrGetSystem(instance, &hmd, &system), "xrGetSystem(head-mounted display)");
    PFN_xrGetOpenGLGraphicsRequirementsKHR requirements = nullptr;
    check(xrGetInstanceProcAddr(instance, "xrGetOpenGLGraphicsRequirementsKHR",
                                reinterpret_cast<PFN_xrVoidFunction*>(&requirements)),
          "xrGetInstanceProcAddr(xrGetOpenGLGraphicsRequirementsKHR)");
    XrGraphicsRequirementsOpenGLKHR gl{XR_TYPE_GRAPHICS_REQUIREMENTS_OPENGL_KHR};
    check(requirements(instance, system, &gl), "xrGetOpenGLGraphicsRequirementsKHR");
    if (gl.minApiVersionSupported > XR_MAKE_VERSION(4, 5, 0))
      throw OpenXrUnavailable("the OpenXR runtime needs OpenGL newer than 4.5" + std::string(kAdvice));
    createActions();
  }

  void createActions() {
    XrActionSetCreateInfo set{XR_TYPE_ACTION_SET_CREATE_INFO};
    std::snprintf(set.actionSetName, XR_MAX_ACTION_SET_NAME_SIZE, "mpscave");
    std::snprintf(set.localizedActionSetName, XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE, "mpscave");
    check(xrCreateActionSet(instance, &set, &actionSet), "xrCreateActionSet");
    hands[0] = path("/user/hand/left");
    hands[1] = path("/user/hand/right");
    auto action = [&](XrAction& out, const char* name, const char* label, XrActionType type) {
      XrActionCreateInfo a{XR_TYPE_ACTION_CREATE_INFO};
      std::snprintf(a.actionName, XR_MAX_ACTION_NAME_SIZE, "%s", name);
      std::snprintf(a.localizedActionName, XR_MAX_LOCALIZED_ACTION_NAME_SIZE, "%s", label);
      a.actionType = type;
      a.countSubactionPaths = 2;
      a.subactionPaths = hands;
      check(xrCreateAction(actionSet, &a, &out), "xrCreateAction");
    };
    action(move, "move", "Move", XR_ACTION_TYPE_VECTOR2F_INPUT);
    action(turn, "turn", "Turn", XR_ACTION_TYPE_VECTOR2F_INPUT);
    action(restart, "restart", "Restart the scene", XR_ACTION_TYPE_BOOLEAN_INPUT);
    action(pause, "pause", "Pause the simulation", XR_ACTION_TYPE_BOOLEAN_INPUT);
    auto suggest = [&](const char* profile, std::initializer_list<std::pair<XrAction, const char*>> list) {
      std::vector<XrActionSuggestedBinding> b;
      for (const auto& [a, p] : list) b.push_back({a, path(p)});
      XrInteractionProfileSuggestedBinding s{XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING};
      s.interactionProfile = path(profile);
      s.countSuggestedBindings = static_cast<std::uint32_t>(b.size());
      s.suggestedBindings = b.data();
      // A runtime may not know every profile; the others still bind.
      xrSuggestInteractionProfileBindings(instance, &s);
    };
    suggest("/interaction_profiles/khr/simple_controller",
            {{restart, "/user/hand/right/input/select/click"}, {pause, "/user/hand/left/input/select/click"}});
    suggest("/interaction_profiles/oculus/touch_controller",
            {{move, "/user/hand/left/input/thumbstick"}, {turn, "/user/hand/right/input/thumbstick"},
             {restart, "/user/hand/right/input/b/click"}, {pause, "/user/hand/right/input/a/click"}});
    suggest("/interaction_profiles/valve/index_controller",
            {{move, "/user/hand/left/input/thumbstick"}, {turn, "/user/hand/right/input/thumbstick"},
             {restart, "/user/hand/right/input/b/click"}, {pause, "/user/hand/right/input/a/click"}});
    suggest("/interaction_profiles/htc/vive_controller",
            {{move, "/user/hand/left/input/trackpad"}, {turn, "/user/hand/right/input/trackpad"},
             {restart, "/user/hand/right/input/menu/click"}, {pause, "/user/hand/left/input/menu/click"}});
    suggest("/interaction_profiles/microsoft/motion_controller",
            {{move, "/user/hand/left/input/thumbstick"}, {turn, "/user/hand/right/input/thumbstick"},
             {restart, "/user/hand/right/input/menu/click"}, {pause, "/user/hand/left/input/menu/click"}});
  }

  void createSession() {
    XrGraphicsBindingEGLMNDX eglBinding{XR_TYPE_GRAPHICS_BINDING_EGL_MNDX};
    eglBinding.getProcAddress = reinterpret_cast<PFNEGLGETPROCADDRESSPROC>(graphics.getProcAddress);
    eglBinding.display = static_cast<EGLDisplay>(graphics.display);
    eglBinding.config = static_cast<EGLConfig>(graphics.config);
    eglBinding.context = static_cast<EGLContext>(graphics.context);
    XrGraphicsBindingOpenGLXlibKHR glxBinding{XR_TYPE_GRAPHICS_BINDING_OPENGL_XLIB_KHR};
    glxBinding.xDisplay = static_cast<Display*>(graphics.xDisplay);
    glxBinding.visualid = graphics.visualId;
    glxBinding.glxFBConfig = static_cast<GLXFBConfig>(graphics.glxFBConfig);
    glxBinding.glxDrawable = static_cast<GLXDrawable>(graphics.glxDrawable);
    glxBinding.glxContext = static_cast<GLXContext>(graphics.glxContext);
    if (graphics.egl != egl)
      throw std::logic_error(std::string("OpenXrSession::start: the runtime takes ") + (egl ? "EGL" : "GLX") +
                             " (see takesEgl())");
    XrSessionCreateInfo info{XR_TYPE_SESSION_CREATE_INFO};
    info.next = egl ? static_cast<const void*>(&eglBinding) : static_cast<const void*>(&glxBinding);
    info.systemId = system;
    check(xrCreateSession(instance, &info, &session), egl ? "xrCreateSession(EGL)" : "xrCreateSession(GLX)");
    ++sessions;
    state = XR_SESSION_STATE_UNKNOWN;
    // Stage space: the water's floor is the user's floor. Local (seated or standing origin) otherwise.
    std::uint32_t count = 0;
    check(xrEnumerateReferenceSpaces(session, 0, &count, nullptr), "xrEnumerateReferenceSpaces");
    std::vector<XrReferenceSpaceType> spaces(count);
    check(xrEnumerateReferenceSpaces(session, count, &count, spaces.data()), "xrEnumerateReferenceSpaces");
    stage = settings.preferStage &&
            std::find(spaces.begin(), spaces.end(), XR_REFERENCE_SPACE_TYPE_STAGE) != spaces.end();
    XrReferenceSpaceCreateInfo s{XR_TYPE_REFERENCE_SPACE_CREATE_INFO};
    s.referenceSpaceType = stage ? XR_REFERENCE_SPACE_TYPE_STAGE : XR_REFERENCE_SPACE_TYPE_LOCAL;
    s.poseInReferenceSpace.orientation.w = 1.0f;
    check(xrCreateReferenceSpace(session, &s, &space), "xrCreateReferenceSpace");
    createSwapchains();
    XrSessionActionSetsAttachInfo attach{XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO};
    attach.countActionSets = 1;
    attach.actionSets = &actionSet;
    check(xrAttachSessionActionSets(session, &attach), "xrAttachSessionActionSets");
  }

  void createSwapchains() {
    std::uint32_t count = 0;
    check(xrEnumerateViewConfigurationViews(instance, system, XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO, 0, &count,
                                            nullptr),
          "xrEnumerateViewConfigurationViews");
    if (count != 2) throw OpenXrUnavailable("the HMD has " + std::to_string(count) + " views; mpscave draws stereo (2)");
    std::vector<XrViewConfigurationView> views(count, {XR_TYPE_VIEW_CONFIGURATION_VIEW});
    check(xrEnumerateViewConfigurationViews(instance, system, XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO, count, &count,
                                            views.data()),
          "xrEnumerateViewConfigurationViews");
    check(xrEnumerateSwapchainFormats(session, 0, &count, nullptr), "xrEnumerateSwapchainFormats");
    std::vector<std::int64_t> formats(count);
    check(xrEnumerateSwapchainFormats(session, count, &count, formats.data()), "xrEnumerateSwapchainFormats");
    // The renderer writes sRGB-encoded bytes: an sRGB image shows them as meant.
    const bool srgb = std::find(formats.begin(), formats.end(), kGlSrgb8Alpha8) != formats.end();
    if (!srgb && std::find(formats.begin(), formats.end(), kGlRgba8) == formats.end())
      throw OpenXrUnavailable("the OpenXR runtime offers neither GL_SRGB8_ALPHA8 nor GL_RGBA8 swapchains");
    for (int e = 0; e < 2; ++e) {
      Eye& eye = eyes[static_cast<std::size_t>(e)];
      const auto scaled = [&](std::uint32_t recommended, std::uint32_t most) {
        return static_cast<int>(std::clamp<double>(std::round(recommended * settings.pixelScale), 16.0, most));
      };
      eye.width = scaled(views[static_cast<std::size_t>(e)].recommendedImageRectWidth,
                         views[static_cast<std::size_t>(e)].maxImageRectWidth);
      eye.height = scaled(views[static_cast<std::size_t>(e)].recommendedImageRectHeight,
                          views[static_cast<std::size_t>(e)].maxImageRectHeight);
      XrSwapchainCreateInfo info{XR_TYPE_SWAPCHAIN_CREATE_INFO};
      info.usageFlags = XR_SWAPCHAIN_USAGE_COLOR_ATTACHMENT_BIT | XR_SWAPCHAIN_USAGE_TRANSFER_DST_BIT;
      info.format = srgb ? kGlSrgb8Alpha8 : kGlRgba8;
      info.sampleCount = 1;
      info.width = static_cast<std::uint32_t>(eye.width);
      info.height = static_cast<std::uint32_t>(eye.height);
      info.faceCount = 1;
      info.arraySize = 1;
      info.mipCount = 1;
      check(xrCreateSwapchain(session, &info, &eye.swapchain), "xrCreateSwapchain");
      std::uint32_t n = 0;
      check(xrEnumerateSwapchainImages(eye.swapchain, 0, &n, nullptr), "xrEnumerateSwapchainImages");
      eye.images.assign(n, {XR_TYPE_SWAPCHAIN_IMAGE_OPENGL_KHR});
      check(xrEnumerateSwapchainImages(eye.swapchain, n, &n,
                                       reinterpret_cast<XrSwapchainImageBaseHeader*>(eye.images.data())),
            "xrEnumerateSwapchainImages");
    }
  }

  void destroySession() {
    for (Eye& e : eyes) {
      if (e.swapchain != XR_NULL_HANDLE) xrDestroySwapchain(e.swapchain);
      e = Eye{};
    }
    if (space != XR_NULL_HANDLE) xrDestroySpace(space);
    space = XR_NULL_HANDLE;
    if (session != XR_NULL_HANDLE) xrDestroySession(session);
    session = XR_NULL_HANDLE;
    running = false;
    state = XR_SESSION_STATE_UNKNOWN;
  }

  /// The action set (a child of the instance), then the instance; both handles null afterwards. Every
  /// path that ends the instance goes through here, so no handle outlives it.
  void destroyInstance() {
    if (actionSet != XR_NULL_HANDLE) xrDestroyActionSet(actionSet);
    actionSet = XR_NULL_HANDLE;
    if (instance != XR_NULL_HANDLE) xrDestroyInstance(instance);
    instance = XR_NULL_HANDLE;
  }

  void onState(XrSessionState s) {
    state = s;
    switch (s) {
      case XR_SESSION_STATE_READY: {
        XrSessionBeginInfo begin{XR_TYPE_SESSION_BEGIN_INFO};
        begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
        check(xrBeginSession(session, &begin), "xrBeginSession");
        running = true;
        break;
      }
      case XR_SESSION_STATE_STOPPING:
        check(xrEndSession(session), "xrEndSession");
        running = false;
        break;
      case XR_SESSION_STATE_LOSS_PENDING: {
        // The runtime lost the session (HMD unplugged, compositor restarted): a new one once the HMD is
        // back (xrGetSystem succeeds again), for up to 30 s.
        std::fprintf(stderr, "openxr: session lost; starting a new one\n");
        destroySession();
        XrSystemGetInfo hmd{XR_TYPE_SYSTEM_GET_INFO};
        hmd.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
        XrResult r = XR_ERROR_FORM_FACTOR_UNAVAILABLE;
        for (int tries = 0; tries < 150; ++tries) {
          r = xrGetSystem(instance, &hmd, &system);
          if (r != XR_ERROR_FORM_FACTOR_UNAVAILABLE) break;
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
        check(r, "xrGetSystem after the session was lost (the HMD did not come back in 30 s)");
        createSession();
        break;
      }
      case XR_SESSION_STATE_EXITING:
        destroySession();
        ended = true;
        break;
      default:
        break;
    }
  }
};

OpenXrSession::OpenXrSession(const OpenXrSettings& settings) : impl_(std::make_unique<Impl>()) {
  impl_->settings = settings;
  try {
    impl_->createInstance();
  } catch (...) {
    impl_->destroyInstance();
    throw;
  }
}

bool OpenXrSession::takesEgl() const { return impl_->egl; }

void OpenXrSession::start(const OpenXrGraphics& graphics) {
  impl_->graphics = graphics;
  try {
    impl_->createSession();
  } catch (...) {
    impl_->destroySession();
    impl_->destroyInstance();
    throw;
  }
}

OpenXrSession::~OpenXrSession() {
  impl_->destroySession();
  impl_->destroyInstance();
}

bool OpenXrSession::update() {
  Impl& m = *impl_;
  if (m.ended) return false;
  XrEventDataBuffer event{XR_TYPE_EVENT_DATA_BUFFER};
  while (true) {
    event = XrEventDataBuffer{XR_TYPE_EVENT_DATA_BUFFER};
    const XrResult r = xrPollEvent(m.instance, &event);
    if (r == XR_EVENT_UNAVAILABLE) break;
    m.check(r, "xrPollEvent");
    if (event.type == XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) {
      m.onState(reinterpret_cast<const XrEventDataSessionStateChanged&>(event).state);
      if (m.ended) return false;
    } else if (event.type == XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING) {
      std::fprintf(stderr, "openxr: the runtime is going away (instance loss pending); ending\n");
      m.destroySession();
      m.ended = true;
      return false;
    }
  }
  return true;
}

bool OpenXrSession::running() const { return impl_->running; }

OpenXrFrame OpenXrSession::beginFrame() {
  Impl& m = *impl_;
  OpenXrFrame frame;
  XrFrameState state{XR_TYPE_FRAME_STATE};
  XrFrameWaitInfo wait{XR_TYPE_FRAME_WAIT_INFO};
  m.check(xrWaitFrame(m.session, &wait, &state), "xrWaitFrame");
  XrFrameBeginInfo begin{XR_TYPE_FRAME_BEGIN_INFO};
  m.check(xrBeginFrame(m.session, &begin), "xrBeginFrame");
  frame.displayTime = state.predictedDisplayTime;
  if (!state.shouldRender) return frame;
  XrViewLocateInfo locate{XR_TYPE_VIEW_LOCATE_INFO};
  locate.viewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
  locate.displayTime = state.predictedDisplayTime;
  locate.space = m.space;
  XrViewState viewState{XR_TYPE_VIEW_STATE};
  std::uint32_t count = 0;
  m.located = {XrView{XR_TYPE_VIEW}, XrView{XR_TYPE_VIEW}};
  m.check(xrLocateViews(m.session, &locate, &viewState, 2, &count, m.located.data()), "xrLocateViews");
  const XrViewStateFlags valid = XR_VIEW_STATE_POSITION_VALID_BIT | XR_VIEW_STATE_ORIENTATION_VALID_BIT;
  if (count != 2 || (viewState.viewStateFlags & valid) != valid) return frame;  // no pose: nothing to draw
  for (int e = 0; e < 2; ++e) {
    Impl::Eye& eye = m.eyes[static_cast<std::size_t>(e)];
    OpenXrEye& out = frame.eyes[static_cast<std::size_t>(e)];
    const XrView& v = m.located[static_cast<std::size_t>(e)];
    out.pose = poseOf(v.pose);
    out.fov = FovAngles{v.fov.angleLeft, v.fov.angleRight, v.fov.angleUp, v.fov.angleDown};
    std::uint32_t index = 0;
    XrSwapchainImageAcquireInfo acquire{XR_TYPE_SWAPCHAIN_IMAGE_ACQUIRE_INFO};
    m.check(xrAcquireSwapchainImage(eye.swapchain, &acquire, &index), "xrAcquireSwapchainImage");
    eye.acquired = true;
    XrSwapchainImageWaitInfo waitImage{XR_TYPE_SWAPCHAIN_IMAGE_WAIT_INFO};
    waitImage.timeout = XR_INFINITE_DURATION;
    m.check(xrWaitSwapchainImage(eye.swapchain, &waitImage), "xrWaitSwapchainImage");
    out.texture = eye.images[index].image;
    out.width = eye.width;
    out.height = eye.height;
  }
  frame.shouldRender = true;
  return frame;
}

void OpenXrSession::endFrame(const OpenXrFrame& frame) {
  Impl& m = *impl_;
  std::array<XrCompositionLayerProjectionView, 2> views{};
  for (int e = 0; e < 2; ++e) {
    Impl::Eye& eye = m.eyes[static_cast<std::size_t>(e)];
    if (eye.acquired) {
      XrSwapchainImageReleaseInfo release{XR_TYPE_SWAPCHAIN_IMAGE_RELEASE_INFO};
      m.check(xrReleaseSwapchainImage(eye.swapchain, &release), "xrReleaseSwapchainImage");
      eye.acquired = false;
    }
    XrCompositionLayerProjectionView& v = views[static_cast<std::size_t>(e)];
    v.type = XR_TYPE_COMPOSITION_LAYER_PROJECTION_VIEW;
    v.pose = m.located[static_cast<std::size_t>(e)].pose;  // exactly what was drawn
    v.fov = m.located[static_cast<std::size_t>(e)].fov;
    v.subImage.swapchain = eye.swapchain;
    v.subImage.imageRect = {{0, 0}, {eye.width, eye.height}};
  }
  XrCompositionLayerProjection layer{XR_TYPE_COMPOSITION_LAYER_PROJECTION};
  layer.space = m.space;
  layer.viewCount = 2;
  layer.views = views.data();
  const XrCompositionLayerBaseHeader* layers[] = {reinterpret_cast<const XrCompositionLayerBaseHeader*>(&layer)};
  XrFrameEndInfo end{XR_TYPE_FRAME_END_INFO};
  end.displayTime = frame.displayTime;
  end.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
  end.layerCount = frame.shouldRender ? 1 : 0;
  end.layers = frame.shouldRender ? layers : nullptr;
  m.check(xrEndFrame(m.session, &end), "xrEndFrame");
}

OpenXrControls OpenXrSession::controls() {
  Impl& m = *impl_;
  OpenXrControls c;
  if (m.state != XR_SESSION_STATE_FOCUSED) return c;  // input only reaches the focused application
  const XrActiveActionSet active{m.actionSet, XR_NULL_PATH};
  XrActionsSyncInfo sync{XR_TYPE_ACTIONS_SYNC_INFO};
  sync.countActiveActionSets = 1;
  sync.activeActionSets = &active;
  if (xrSyncActions(m.session, &sync) != XR_SUCCESS) return c;
  auto vector = [&](XrAction a) {
    XrActionStateGetInfo get{XR_TYPE_ACTION_STATE_GET_INFO};
    get.action = a;
    XrActionStateVector2f s{XR_TYPE_ACTION_STATE_VECTOR2F};
    if (XR_FAILED(xrGetActionStateVector2f(m.session, &get, &s)) || !s.isActive) return Eigen::Vector2f(0, 0);
    return Eigen::Vector2f(s.currentState.x, s.currentState.y);
  };
  auto pressed = [&](XrAction a) {
    XrActionStateGetInfo get{XR_TYPE_ACTION_STATE_GET_INFO};
    get.action = a;
    XrActionStateBoolean s{XR_TYPE_ACTION_STATE_BOOLEAN};
    return XR_SUCCEEDED(xrGetActionStateBoolean(m.session, &get, &s)) && s.isActive && s.changedSinceLastSync &&
           s.currentState;
  };
  c.move = vector(m.move);
  c.turn = vector(m.turn).x();
  c.restart = pressed(m.restart);
  c.pause = pressed(m.pause);
  return c;
}

void OpenXrSession::requestExit() {
  Impl& m = *impl_;
  if (m.running) {
    m.exitRequested = true;
    m.check(xrRequestExitSession(m.session), "xrRequestExitSession");
  } else {
    m.destroySession();
    m.ended = true;
  }
}

std::string OpenXrSession::stateName() const { return stateWord(impl_->state); }
std::string OpenXrSession::spaceName() const { return impl_->stage ? "stage" : "local"; }
std::string OpenXrSession::runtimeName() const { return impl_->runtime; }
int OpenXrSession::sessionsCreated() const { return impl_->sessions; }

}  // namespace mpscave::vr
