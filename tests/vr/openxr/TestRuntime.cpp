// A small OpenXR runtime for the tests (no HMD needed): the loader finds it through XR_RUNTIME_JSON and
// negotiates with xrNegotiateLoaderRuntimeInterface; it implements the calls mpscave makes, with one
// simulated HMD (head at 1.6 m in stage space, the fields of view of tests/vr/data/xr_test_hmd.json) and
// swapchain images as GL textures.
//
// With the EGL binding (XR_MNDX_egl_enable) it does what a real runtime's EGL path does (Monado's
// oxr_session_gfx_egl.c and comp_egl_client.c): every EGL and GL function it calls is looked up through
// the application's getProcAddress, it checks the context's client API, creates a GL context of its own
// shared with the application's, and does its own GL work (swapchain images, reading a submitted image)
// in that context, saving and restoring the application's current context around it. A null pointer or a
// failed call fails xrCreateSession. With the GLX binding it works in the application's current context.
//
// What it saw goes to $MPSCAVE_TEST_XR_OUT: events.log (one line per call of interest and state change),
// frames.jsonl (one line per xrEndFrame: layers, views, poses, fields of view) and the eye images each
// frame submitted (frame_NNNNN_{left,right}.rgba: raw RGBA rows, bottom row first as GL reads them).
// $MPSCAVE_TEST_XR_SCRIPT: comma-separated "loss_at=N" (session loss after frame N), "exit_at=N" (the user
// quits from the runtime after frame N), "no_stage" (no stage space), "restart_at=N" (the restart button
// pressed at frame N), "pause_at=N" (the pause button), "fail_instance" (xrCreateInstance refuses),
// "no_egl" (no XR_MNDX_egl_enable, like SteamVR: the application must bind a GLX context).
//
// Only xrNegotiateLoaderRuntimeInterface is exported; every other entry point is static and reached
// through xrGetInstanceProcAddr (a runtime's own symbols must not collide with the loader's).

#include <epoxy/egl.h>  // EGL, GLX and GL through epoxy, as the application's renderer
#include <epoxy/gl.h>
#include <epoxy/glx.h>
#define XR_USE_GRAPHICS_API_OPENGL
#define XR_USE_PLATFORM_EGL
#define XR_USE_PLATFORM_XLIB
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace {

// The loader's negotiation structures (OpenXR-SDK loader_interfaces.h; Debian's 1.0.20 headers lack them).
enum XrLoaderInterfaceStructs { kStructLoaderInfo = 1, kStructRuntimeRequest = 3 };
struct XrNegotiateLoaderInfo {
  XrLoaderInterfaceStructs structType;
  uint32_t structVersion;
  size_t structSize;
  uint32_t minInterfaceVersion;
  uint32_t maxInterfaceVersion;
  XrVersion minApiVersion;
  XrVersion maxApiVersion;
};
struct XrNegotiateRuntimeRequest {
  XrLoaderInterfaceStructs structType;
  uint32_t structVersion;
  size_t structSize;
  uint32_t runtimeInterfaceVersion;
  XrVersion runtimeApiVersion;
  PFN_xrGetInstanceProcAddr getInstanceProcAddr;
};

constexpr float kPi = 3.14159265358979f;
float rad(float deg) { return deg * kPi / 180.0f; }

struct Swapchain {
  std::vector<GLuint> textures;
  int width = 0, height = 0;
  int64_t format = 0;
  int acquired = -1, next = 0, lastReleased = -1;
};

struct Script {
  int lossAt = -1, exitAt = -1, restartAt = -1, pauseAt = -1;
  bool noStage = false, failInstance = false, noEgl = false;
};

// The GL functions the runtime calls: from the application's getProcAddress (EGL binding) or from epoxy
// (GLX binding).
struct GlFunctions {
  PFNGLGENTEXTURESPROC genTextures = nullptr;
  PFNGLDELETETEXTURESPROC deleteTextures = nullptr;
  PFNGLBINDTEXTUREPROC bindTexture = nullptr;
  PFNGLTEXSTORAGE2DPROC texStorage2D = nullptr;
  PFNGLGETTEXIMAGEPROC getTexImage = nullptr;
  PFNGLPIXELSTOREIPROC pixelStorei = nullptr;
  PFNGLBINDBUFFERPROC bindBuffer = nullptr;
  PFNGLGETERRORPROC getError = nullptr;
  PFNGLFINISHPROC finish = nullptr;
  PFNGLGETSTRINGPROC getString = nullptr;
};

// The application's EGL objects and the runtime's own context shared with them.
struct EglSide {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLConfig config = nullptr;
  EGLContext appContext = EGL_NO_CONTEXT;
  EGLContext own = EGL_NO_CONTEXT;
  PFNEGLGETERRORPROC getError = nullptr;
  PFNEGLQUERYCONTEXTPROC queryContext = nullptr;
  PFNEGLQUERYSTRINGPROC queryString = nullptr;
  PFNEGLGETCURRENTDISPLAYPROC getCurrentDisplay = nullptr;
  PFNEGLGETCURRENTCONTEXTPROC getCurrentContext = nullptr;
  PFNEGLGETCURRENTSURFACEPROC getCurrentSurface = nullptr;
  PFNEGLMAKECURRENTPROC makeCurrent = nullptr;
  PFNEGLCREATECONTEXTPROC createContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroyContext = nullptr;
};

struct Runtime {
  Script script;
  std::string out;
  std::ofstream events;
  bool instance = false;
  bool session = false;
  bool running = false;  // between xrBeginSession and xrEndSession
  XrSessionState state = XR_SESSION_STATE_UNKNOWN;
  bool exitRequested = false;
  std::deque<XrEventDataBuffer> queue;
  std::map<uint64_t, Swapchain> swapchains;
  std::map<uint64_t, XrReferenceSpaceType> spaces;
  uint64_t nextHandle = 1;
  int64_t frame = 0;      // xrEndFrame calls over all sessions
  int64_t waited = 0;     // xrWaitFrame calls
  int sessions = 0;
  std::map<std::string, XrPath> paths;
  std::vector<std::string> pathNames{""};
  std::map<uint64_t, std::string> actions;  // handle -> name
  std::vector<std::string> suggestedProfiles;
  bool egl = false;  // the session's binding
  EglSide eglSide;
  GlFunctions gl;
};

Runtime& rt() {
  static Runtime r;
  return r;
}

void log(const std::string& line) {
  if (rt().events.is_open()) rt().events << line << std::endl;
}

// Runs `work` in the runtime's own context (EGL binding), restoring whatever was current before, as
// Monado's eglutils_context_save/restore do; with the GLX binding, in the current context. False when
// a context switch failed.
template <class Work>
bool inRuntimeContext(Work&& work) {
  Runtime& r = rt();
  if (!r.egl) {
    work();
    return true;
  }
  EglSide& e = r.eglSide;
  const EGLDisplay display = e.getCurrentDisplay();
  const EGLContext context = e.getCurrentContext();
  const EGLSurface draw = e.getCurrentSurface(EGL_DRAW), read = e.getCurrentSurface(EGL_READ);
  if (!e.makeCurrent(e.display, EGL_NO_SURFACE, EGL_NO_SURFACE, e.own)) {
    log("egl: eglMakeCurrent(runtime context) failed");
    return false;
  }
  work();
  const bool restored = display == EGL_NO_DISPLAY
                            ? e.makeCurrent(e.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT)
                            : e.makeCurrent(display, draw, read, context);
  if (!restored) log("egl: restoring the application's context failed");
  return restored;
}

// Sets up the EGL binding as a real runtime does; on failure logs why and returns false.
bool bindEgl(const XrGraphicsBindingEGLMNDX& binding) {
  Runtime& r = rt();
  auto fail = [](const std::string& why) {
    log("egl binding refused: " + why);
    return false;
  };
  if (!binding.getProcAddress) return fail("getProcAddress is null");
  if (!binding.display || !binding.context) return fail("no display or context");
  EglSide e;
  e.display = binding.display;
  e.config = binding.config;
  e.appContext = binding.context;
  bool missing = false;
  std::string missingNames;
  auto load = [&](auto& pointer, const char* name) {
    pointer = reinterpret_cast<std::remove_reference_t<decltype(pointer)>>(binding.getProcAddress(name));
    if (!pointer) {
      missing = true;
      missingNames += std::string(" ") + name;
    }
  };
  load(e.getError, "eglGetError");
  load(e.queryContext, "eglQueryContext");
  load(e.queryString, "eglQueryString");
  load(e.getCurrentDisplay, "eglGetCurrentDisplay");
  load(e.getCurrentContext, "eglGetCurrentContext");
  load(e.getCurrentSurface, "eglGetCurrentSurface");
  load(e.makeCurrent, "eglMakeCurrent");
  load(e.createContext, "eglCreateContext");
  load(e.destroyContext, "eglDestroyContext");
  GlFunctions gl;
  load(gl.genTextures, "glGenTextures");
  load(gl.deleteTextures, "glDeleteTextures");
  load(gl.bindTexture, "glBindTexture");
  load(gl.texStorage2D, "glTexStorage2D");
  load(gl.getTexImage, "glGetTexImage");
  load(gl.pixelStorei, "glPixelStorei");
  load(gl.bindBuffer, "glBindBuffer");
  load(gl.getError, "glGetError");
  load(gl.finish, "glFinish");
  load(gl.getString, "glGetString");
  if (missing) return fail("getProcAddress gave null for" + missingNames);
  if (e.getCurrentContext() != e.appContext) return fail("the binding's context is not current");
  EGLint api = 0;
  if (!e.queryContext(e.display, e.appContext, EGL_CONTEXT_CLIENT_TYPE, &api))
    return fail("eglQueryContext(EGL_CONTEXT_CLIENT_TYPE) failed, error " + std::to_string(e.getError()));
  if (api != EGL_OPENGL_API)
    return fail("the context is not an OpenGL context (client type " + std::to_string(api) + ")");
  if (!e.config) {
    const char* extensions = e.queryString(e.display, EGL_EXTENSIONS);
    if (!extensions || !std::strstr(extensions, "EGL_KHR_no_config_context"))
      return fail("no EGLConfig and no EGL_KHR_no_config_context");
  }
  // A context of the runtime's own, sharing the application's objects (OpenGL 3.3 core is enough).
  const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                               3,
                               EGL_CONTEXT_MINOR_VERSION,
                               3,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  e.own = e.createContext(e.display, e.config, e.appContext, attributes);
  if (e.own == EGL_NO_CONTEXT)
    return fail("eglCreateContext(shared with the application's) failed, error " +
                std::to_string(e.getError()));
  r.egl = true;
  r.eglSide = e;
  r.gl = gl;
  std::string version;
  const bool switched = inRuntimeContext([&] {
    const GLubyte* v = r.gl.getString(GL_VERSION);
    version = v ? reinterpret_cast<const char*>(v) : "";
  });
  if (!switched || version.empty() || e.getCurrentContext() != e.appContext) {
    e.destroyContext(e.display, e.own);
    r.egl = false;
    return fail(!switched         ? "switching to the runtime's context failed"
                : version.empty() ? "glGetString(GL_VERSION) gave null in the runtime's context"
                                  : "the application's context was not restored");
  }
  log("egl shared context, OpenGL " + version);
  return true;
}

void bindGlx() {
  Runtime& r = rt();
  r.egl = false;
  r.gl = {glGenTextures, glDeleteTextures, glBindTexture, glTexStorage2D, glGetTexImage,
          glPixelStorei, glBindBuffer,     glGetError,    glFinish,       glGetString};
}

const char* stateName(XrSessionState s) {
  switch (s) {
    case XR_SESSION_STATE_IDLE: return "idle";
    case XR_SESSION_STATE_READY: return "ready";
    case XR_SESSION_STATE_SYNCHRONIZED: return "synchronized";
    case XR_SESSION_STATE_VISIBLE: return "visible";
    case XR_SESSION_STATE_FOCUSED: return "focused";
    case XR_SESSION_STATE_STOPPING: return "stopping";
    case XR_SESSION_STATE_LOSS_PENDING: return "loss_pending";
    case XR_SESSION_STATE_EXITING: return "exiting";
    default: return "unknown";
  }
}

XrSession sessionHandle() { return reinterpret_cast<XrSession>(static_cast<uintptr_t>(0x5e55)); }

void setState(XrSessionState s) {
  rt().state = s;
  XrEventDataBuffer b{};
  auto* e = reinterpret_cast<XrEventDataSessionStateChanged*>(&b);
  e->type = XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED;
  e->session = sessionHandle();
  e->state = s;
  e->time = rt().waited * 11111111;
  rt().queue.push_back(b);
  log(std::string("state ") + stateName(s));
}

// The simulated head: at (0, 1.6, 0) in stage space (the local space's origin is the head's start), eyes
// 63 mm apart along its x axis, looking down -z; fields of view as tests/vr/data/xr_test_hmd.json.
constexpr float kIpd = 0.063f;
constexpr int kWidth = 320, kHeight = 336;
XrFovf fovOf(int eye) {
  return eye == 0 ? XrFovf{rad(-50), rad(43), rad(45), rad(-52)} : XrFovf{rad(-43), rad(50), rad(45), rad(-52)};
}
XrPosef headIn(XrReferenceSpaceType space) {
  XrPosef p{};
  p.orientation.w = 1.0f;
  p.position.y = space == XR_REFERENCE_SPACE_TYPE_STAGE ? 1.6f : 0.0f;
  return p;
}

// ---- instance -------------------------------------------------------------------------------------------

XrResult XRAPI_CALL enumerateInstanceExtensions(const char* layer, uint32_t capacity, uint32_t* count,
                                                XrExtensionProperties* props) {
  if (layer) return XR_ERROR_API_LAYER_NOT_PRESENT;
  const char* names[] = {XR_KHR_OPENGL_ENABLE_EXTENSION_NAME, XR_MNDX_EGL_ENABLE_EXTENSION_NAME};
  const char* script = std::getenv("MPSCAVE_TEST_XR_SCRIPT");  // read before xrCreateInstance
  const uint32_t n = script && std::strstr(script, "no_egl") ? 1 : 2;
  *count = n;
  if (capacity == 0) return XR_SUCCESS;
  if (capacity < n) return XR_ERROR_SIZE_INSUFFICIENT;
  for (uint32_t i = 0; i < n; ++i) {
    std::snprintf(props[i].extensionName, XR_MAX_EXTENSION_NAME_SIZE, "%s", names[i]);
    props[i].extensionVersion = 1;
  }
  return XR_SUCCESS;
}

XrResult XRAPI_CALL createInstance(const XrInstanceCreateInfo* info, XrInstance* instance) {
  Runtime& r = rt();
  if (const char* s = std::getenv("MPSCAVE_TEST_XR_SCRIPT")) {
    std::stringstream in(s);
    std::string item;
    while (std::getline(in, item, ',')) {
      const auto eq = item.find('=');
      const std::string key = item.substr(0, eq);
      const int value = eq == std::string::npos ? 0 : std::atoi(item.c_str() + eq + 1);
      if (key == "loss_at") r.script.lossAt = value;
      if (key == "exit_at") r.script.exitAt = value;
      if (key == "restart_at") r.script.restartAt = value;
      if (key == "pause_at") r.script.pauseAt = value;
      if (key == "no_stage") r.script.noStage = true;
      if (key == "fail_instance") r.script.failInstance = true;
      if (key == "no_egl") r.script.noEgl = true;
    }
  }
  if (const char* o = std::getenv("MPSCAVE_TEST_XR_OUT")) {
    r.out = o;
    r.events.open(r.out + "/events.log", std::ios::app);
  }
  if (r.script.failInstance) return XR_ERROR_INITIALIZATION_FAILED;
  for (uint32_t i = 0; i < info->enabledExtensionCount; ++i) {
    const std::string e = info->enabledExtensionNames[i];
    if (e != XR_KHR_OPENGL_ENABLE_EXTENSION_NAME && (e != XR_MNDX_EGL_ENABLE_EXTENSION_NAME || r.script.noEgl))
      return XR_ERROR_EXTENSION_NOT_PRESENT;
    log("extension " + e);
  }
  log(std::string("instance ") + info->applicationInfo.applicationName);
  r.instance = true;
  *instance = reinterpret_cast<XrInstance>(static_cast<uintptr_t>(0x1257));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL destroyInstance(XrInstance) {
  log("destroy instance");
  rt().instance = false;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL getInstanceProperties(XrInstance, XrInstanceProperties* p) {
  p->runtimeVersion = XR_MAKE_VERSION(0, 1, 0);
  std::snprintf(p->runtimeName, XR_MAX_RUNTIME_NAME_SIZE, "mpscave test runtime");
  return XR_SUCCESS;
}

XrResult XRAPI_CALL pollEvent(XrInstance, XrEventDataBuffer* b) {
  if (rt().queue.empty()) return XR_EVENT_UNAVAILABLE;
  *b = rt().queue.front();
  rt().queue.pop_front();
  return XR_SUCCESS;
}

XrResult XRAPI_CALL resultToString(XrInstance, XrResult value, char buffer[XR_MAX_RESULT_STRING_SIZE]) {
#define MPSCAVE_RESULT_CASE(name, v) \
  case v:                            \
    std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "%s", #name); \
    return XR_SUCCESS;
  switch (static_cast<int>(value)) { XR_LIST_ENUM_XrResult(MPSCAVE_RESULT_CASE) }
#undef MPSCAVE_RESULT_CASE
  std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "XR_UNKNOWN_%d", static_cast<int>(value));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL structureTypeToString(XrInstance, XrStructureType value, char buffer[XR_MAX_STRUCTURE_NAME_SIZE]) {
  std::snprintf(buffer, XR_MAX_STRUCTURE_NAME_SIZE, "XR_STRUCTURE_%d", static_cast<int>(value));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL getSystem(XrInstance, const XrSystemGetInfo* info, XrSystemId* id) {
  if (info->formFactor != XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY) return XR_ERROR_FORM_FACTOR_UNSUPPORTED;
  *id = 1;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL getSystemProperties(XrInstance, XrSystemId, XrSystemProperties* p) {
  p->systemId = 1;
  p->vendorId = 0;
  std::snprintf(p->systemName, XR_MAX_SYSTEM_NAME_SIZE, "simulated HMD");
  p->graphicsProperties.maxSwapchainImageWidth = 4096;
  p->graphicsProperties.maxSwapchainImageHeight = 4096;
  p->graphicsProperties.maxLayerCount = 16;
  p->trackingProperties.orientationTracking = XR_TRUE;
  p->trackingProperties.positionTracking = XR_TRUE;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL enumerateBlendModes(XrInstance, XrSystemId, XrViewConfigurationType, uint32_t cap, uint32_t* n,
                                        XrEnvironmentBlendMode* modes) {
  *n = 1;
  if (cap >= 1) modes[0] = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL enumerateViewConfigurations(XrInstance, XrSystemId, uint32_t cap, uint32_t* n,
                                                XrViewConfigurationType* types) {
  *n = 1;
  if (cap >= 1) types[0] = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL enumerateViewConfigurationViews(XrInstance, XrSystemId, XrViewConfigurationType type, uint32_t cap,
                                                    uint32_t* n, XrViewConfigurationView* views) {
  if (type != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO) return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
  *n = 2;
  if (cap == 0) return XR_SUCCESS;
  if (cap < 2) return XR_ERROR_SIZE_INSUFFICIENT;
  for (int i = 0; i < 2; ++i) {
    views[i].recommendedImageRectWidth = kWidth;
    views[i].recommendedImageRectHeight = kHeight;
    views[i].maxImageRectWidth = 4096;
    views[i].maxImageRectHeight = 4096;
    views[i].recommendedSwapchainSampleCount = 1;
    views[i].maxSwapchainSampleCount = 1;
  }
  return XR_SUCCESS;
}

XrResult XRAPI_CALL getOpenGLGraphicsRequirements(XrInstance, XrSystemId, XrGraphicsRequirementsOpenGLKHR* r) {
  r->minApiVersionSupported = XR_MAKE_VERSION(4, 0, 0);
  r->maxApiVersionSupported = XR_MAKE_VERSION(4, 6, 0);
  log("graphics requirements");
  return XR_SUCCESS;
}

XrResult XRAPI_CALL stringToPath(XrInstance, const char* s, XrPath* path) {
  Runtime& r = rt();
  auto it = r.paths.find(s);
  if (it == r.paths.end()) {
    it = r.paths.emplace(s, static_cast<XrPath>(r.pathNames.size())).first;
    r.pathNames.push_back(s);
  }
  *path = it->second;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL pathToString(XrInstance, XrPath path, uint32_t cap, uint32_t* n, char* buffer) {
  if (path == 0 || path >= rt().pathNames.size()) return XR_ERROR_PATH_INVALID;
  const std::string& s = rt().pathNames[path];
  *n = static_cast<uint32_t>(s.size() + 1);
  if (cap >= *n) std::memcpy(buffer, s.c_str(), *n);
  return XR_SUCCESS;
}

// ---- actions (no controllers are connected; the restart button can be scripted) ----------------------------

XrResult XRAPI_CALL createActionSet(XrInstance, const XrActionSetCreateInfo* info, XrActionSet* set) {
  log(std::string("action set ") + info->actionSetName);
  *set = reinterpret_cast<XrActionSet>(static_cast<uintptr_t>(rt().nextHandle++ + 0x1000));
  return XR_SUCCESS;
}
XrResult XRAPI_CALL destroyActionSet(XrActionSet) { return XR_SUCCESS; }
XrResult XRAPI_CALL createAction(XrActionSet, const XrActionCreateInfo* info, XrAction* action) {
  const uint64_t h = rt().nextHandle++ + 0x2000;
  rt().actions[h] = info->actionName;
  *action = reinterpret_cast<XrAction>(static_cast<uintptr_t>(h));
  return XR_SUCCESS;
}
XrResult XRAPI_CALL destroyAction(XrAction) { return XR_SUCCESS; }
XrResult XRAPI_CALL suggestBindings(XrInstance, const XrInteractionProfileSuggestedBinding* s) {
  const std::string profile = rt().pathNames.at(s->interactionProfile);
  rt().suggestedProfiles.push_back(profile);
  log("suggested " + profile + " " + std::to_string(s->countSuggestedBindings));
  return XR_SUCCESS;
}
XrResult XRAPI_CALL attachActionSets(XrSession, const XrSessionActionSetsAttachInfo* info) {
  log("attached " + std::to_string(info->countActionSets));
  return XR_SUCCESS;
}
XrResult XRAPI_CALL syncActions(XrSession, const XrActionsSyncInfo*) {
  return rt().state == XR_SESSION_STATE_FOCUSED ? XR_SUCCESS : XR_SESSION_NOT_FOCUSED;
}
XrResult XRAPI_CALL getActionStateBoolean(XrSession, const XrActionStateGetInfo* info, XrActionStateBoolean* s) {
  const std::string name = rt().actions[reinterpret_cast<uintptr_t>(info->action)];
  const int at = name == "restart" ? rt().script.restartAt : name == "pause" ? rt().script.pauseAt : -1;
  const bool pressed = at >= 0 && rt().frame == at;
  s->currentState = pressed ? XR_TRUE : XR_FALSE;
  s->changedSinceLastSync = pressed ? XR_TRUE : XR_FALSE;
  s->isActive = XR_TRUE;
  s->lastChangeTime = 0;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL getActionStateVector2f(XrSession, const XrActionStateGetInfo*, XrActionStateVector2f* s) {
  s->currentState = {0.0f, 0.0f};
  s->changedSinceLastSync = XR_FALSE;
  s->isActive = XR_FALSE;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL getCurrentInteractionProfile(XrSession, XrPath, XrInteractionProfileState* s) {
  s->interactionProfile = XR_NULL_PATH;
  return XR_SUCCESS;
}

// ---- session --------------------------------------------------------------------------------------------

XrResult XRAPI_CALL createSession(XrInstance, const XrSessionCreateInfo* info, XrSession* session) {
  Runtime& r = rt();
  if (r.session) return XR_ERROR_LIMIT_REACHED;
  const auto* base = static_cast<const XrBaseInStructure*>(info->next);
  std::string binding;
  if (base && base->type == XR_TYPE_GRAPHICS_BINDING_EGL_MNDX && !r.script.noEgl) {
    if (!bindEgl(*static_cast<const XrGraphicsBindingEGLMNDX*>(info->next)))
      return XR_ERROR_GRAPHICS_DEVICE_INVALID;
    binding = "egl";
  } else if (base && base->type == XR_TYPE_GRAPHICS_BINDING_OPENGL_XLIB_KHR) {
    const auto* glx = static_cast<const XrGraphicsBindingOpenGLXlibKHR*>(info->next);
    if (!glx->xDisplay || !glx->glxContext || glXGetCurrentContext() != glx->glxContext ||
        glXGetCurrentDrawable() != glx->glxDrawable || glx->visualid == 0 || !glx->glxFBConfig)
      return XR_ERROR_GRAPHICS_DEVICE_INVALID;
    bindGlx();
    binding = "glx";
  } else {
    return XR_ERROR_GRAPHICS_DEVICE_INVALID;
  }
  r.session = true;
  r.exitRequested = false;
  ++r.sessions;
  log("session " + std::to_string(r.sessions) + " " + binding);
  setState(XR_SESSION_STATE_IDLE);
  setState(XR_SESSION_STATE_READY);
  *session = sessionHandle();
  return XR_SUCCESS;
}

XrResult XRAPI_CALL destroySession(XrSession) {
  Runtime& r = rt();
  inRuntimeContext([&] {
    for (auto& [h, s] : r.swapchains)
      r.gl.deleteTextures(static_cast<GLsizei>(s.textures.size()), s.textures.data());
  });
  if (r.egl) r.eglSide.destroyContext(r.eglSide.display, r.eglSide.own);
  r.egl = false;
  r.swapchains.clear();
  r.spaces.clear();
  r.session = false;
  r.running = false;
  r.queue.clear();
  r.state = XR_SESSION_STATE_UNKNOWN;
  log("destroy session");
  return XR_SUCCESS;
}

XrResult XRAPI_CALL enumerateReferenceSpaces(XrSession, uint32_t cap, uint32_t* n, XrReferenceSpaceType* types) {
  std::vector<XrReferenceSpaceType> t = {XR_REFERENCE_SPACE_TYPE_VIEW, XR_REFERENCE_SPACE_TYPE_LOCAL};
  if (!rt().script.noStage) t.push_back(XR_REFERENCE_SPACE_TYPE_STAGE);
  *n = static_cast<uint32_t>(t.size());
  if (cap == 0) return XR_SUCCESS;
  if (cap < t.size()) return XR_ERROR_SIZE_INSUFFICIENT;
  std::copy(t.begin(), t.end(), types);
  return XR_SUCCESS;
}

XrResult XRAPI_CALL createReferenceSpace(XrSession, const XrReferenceSpaceCreateInfo* info, XrSpace* space) {
  if (info->referenceSpaceType == XR_REFERENCE_SPACE_TYPE_STAGE && rt().script.noStage)
    return XR_ERROR_REFERENCE_SPACE_UNSUPPORTED;
  const uint64_t h = rt().nextHandle++ + 0x3000;
  rt().spaces[h] = info->referenceSpaceType;
  log(std::string("space ") + (info->referenceSpaceType == XR_REFERENCE_SPACE_TYPE_STAGE   ? "stage"
                               : info->referenceSpaceType == XR_REFERENCE_SPACE_TYPE_LOCAL ? "local"
                                                                                           : "view"));
  *space = reinterpret_cast<XrSpace>(static_cast<uintptr_t>(h));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL createActionSpace(XrSession, const XrActionSpaceCreateInfo*, XrSpace* space) {
  const uint64_t h = rt().nextHandle++ + 0x3000;
  rt().spaces[h] = XR_REFERENCE_SPACE_TYPE_VIEW;
  *space = reinterpret_cast<XrSpace>(static_cast<uintptr_t>(h));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL destroySpace(XrSpace space) {
  rt().spaces.erase(reinterpret_cast<uintptr_t>(space));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL locateSpace(XrSpace, XrSpace, XrTime, XrSpaceLocation* location) {
  location->locationFlags = 0;  // no controllers
  return XR_SUCCESS;
}

XrResult XRAPI_CALL enumerateSwapchainFormats(XrSession, uint32_t cap, uint32_t* n, int64_t* formats) {
  *n = 2;
  if (cap == 0) return XR_SUCCESS;
  if (cap < 2) return XR_ERROR_SIZE_INSUFFICIENT;
  formats[0] = GL_SRGB8_ALPHA8;
  formats[1] = GL_RGBA8;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL createSwapchain(XrSession, const XrSwapchainCreateInfo* info, XrSwapchain* swapchain) {
  if (info->format != GL_SRGB8_ALPHA8 && info->format != GL_RGBA8) return XR_ERROR_SWAPCHAIN_FORMAT_UNSUPPORTED;
  Swapchain s;
  s.width = static_cast<int>(info->width);
  s.height = static_cast<int>(info->height);
  s.format = info->format;
  s.textures.resize(3);
  const GlFunctions& gl = rt().gl;
  GLenum error = GL_NO_ERROR;
  const bool switched = inRuntimeContext([&] {
    gl.genTextures(3, s.textures.data());
    for (GLuint t : s.textures) {
      gl.bindTexture(GL_TEXTURE_2D, t);
      gl.texStorage2D(GL_TEXTURE_2D, 1, static_cast<GLenum>(info->format), s.width, s.height);
    }
    gl.bindTexture(GL_TEXTURE_2D, 0);
    error = gl.getError();
    gl.finish();  // the images exist before the application's context uses them
  });
  if (!switched || error != GL_NO_ERROR) return XR_ERROR_RUNTIME_FAILURE;
  const uint64_t h = rt().nextHandle++ + 0x4000;
  rt().swapchains[h] = s;
  log("swapchain " + std::to_string(s.width) + "x" + std::to_string(s.height) +
      (info->format == GL_SRGB8_ALPHA8 ? " srgb" : " linear"));
  *swapchain = reinterpret_cast<XrSwapchain>(static_cast<uintptr_t>(h));
  return XR_SUCCESS;
}

Swapchain* swapchainOf(XrSwapchain h) {
  auto it = rt().swapchains.find(reinterpret_cast<uintptr_t>(h));
  return it == rt().swapchains.end() ? nullptr : &it->second;
}

XrResult XRAPI_CALL destroySwapchain(XrSwapchain h) {
  Swapchain* s = swapchainOf(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  inRuntimeContext(
      [&] { rt().gl.deleteTextures(static_cast<GLsizei>(s->textures.size()), s->textures.data()); });
  rt().swapchains.erase(reinterpret_cast<uintptr_t>(h));
  return XR_SUCCESS;
}

XrResult XRAPI_CALL enumerateSwapchainImages(XrSwapchain h, uint32_t cap, uint32_t* n, XrSwapchainImageBaseHeader* images) {
  Swapchain* s = swapchainOf(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  *n = static_cast<uint32_t>(s->textures.size());
  if (cap == 0) return XR_SUCCESS;
  if (cap < *n) return XR_ERROR_SIZE_INSUFFICIENT;
  auto* gl = reinterpret_cast<XrSwapchainImageOpenGLKHR*>(images);
  for (uint32_t i = 0; i < *n; ++i) {
    if (gl[i].type != XR_TYPE_SWAPCHAIN_IMAGE_OPENGL_KHR) return XR_ERROR_VALIDATION_FAILURE;
    gl[i].image = s->textures[i];
  }
  return XR_SUCCESS;
}

XrResult XRAPI_CALL acquireSwapchainImage(XrSwapchain h, const XrSwapchainImageAcquireInfo*, uint32_t* index) {
  Swapchain* s = swapchainOf(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (s->acquired >= 0) return XR_ERROR_CALL_ORDER_INVALID;
  s->acquired = s->next;
  s->next = (s->next + 1) % static_cast<int>(s->textures.size());
  *index = static_cast<uint32_t>(s->acquired);
  return XR_SUCCESS;
}

XrResult XRAPI_CALL waitSwapchainImage(XrSwapchain h, const XrSwapchainImageWaitInfo*) {
  return swapchainOf(h) && swapchainOf(h)->acquired >= 0 ? XR_SUCCESS : XR_ERROR_CALL_ORDER_INVALID;
}

XrResult XRAPI_CALL releaseSwapchainImage(XrSwapchain h, const XrSwapchainImageReleaseInfo*) {
  Swapchain* s = swapchainOf(h);
  if (!s || s->acquired < 0) return XR_ERROR_CALL_ORDER_INVALID;
  s->lastReleased = s->acquired;
  s->acquired = -1;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL beginSession(XrSession, const XrSessionBeginInfo* info) {
  if (rt().state != XR_SESSION_STATE_READY) return XR_ERROR_SESSION_NOT_READY;
  if (info->primaryViewConfigurationType != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO)
    return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
  log("begin session");
  rt().running = true;
  setState(XR_SESSION_STATE_SYNCHRONIZED);
  setState(XR_SESSION_STATE_VISIBLE);
  setState(XR_SESSION_STATE_FOCUSED);
  return XR_SUCCESS;
}

XrResult XRAPI_CALL endSession(XrSession) {
  if (rt().state != XR_SESSION_STATE_STOPPING) return XR_ERROR_SESSION_NOT_STOPPING;
  log("end session");
  rt().running = false;
  setState(XR_SESSION_STATE_IDLE);
  if (rt().exitRequested) setState(XR_SESSION_STATE_EXITING);
  return XR_SUCCESS;
}

XrResult XRAPI_CALL requestExitSession(XrSession) {
  log("request exit");
  rt().exitRequested = true;
  setState(XR_SESSION_STATE_STOPPING);
  return XR_SUCCESS;
}

XrResult XRAPI_CALL waitFrame(XrSession, const XrFrameWaitInfo*, XrFrameState* state) {
  Runtime& r = rt();
  if (!r.running) return XR_ERROR_SESSION_NOT_RUNNING;
  ++r.waited;
  state->predictedDisplayPeriod = 11111111;
  state->predictedDisplayTime = r.waited * 11111111;
  state->shouldRender = r.state == XR_SESSION_STATE_VISIBLE || r.state == XR_SESSION_STATE_FOCUSED;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL beginFrame(XrSession, const XrFrameBeginInfo*) { return XR_SUCCESS; }

std::string poseJson(const XrPosef& p) {
  std::ostringstream s;
  s << "[" << p.position.x << "," << p.position.y << "," << p.position.z << "," << p.orientation.x << ","
    << p.orientation.y << "," << p.orientation.z << "," << p.orientation.w << "]";
  return s.str();
}

XrResult XRAPI_CALL endFrame(XrSession, const XrFrameEndInfo* info) {
  Runtime& r = rt();
  std::ostringstream line;
  line << "{\"frame\":" << r.frame << ",\"session\":" << r.sessions << ",\"state\":\"" << stateName(r.state)
       << "\",\"display_time\":" << info->displayTime << ",\"layers\":[";
  for (uint32_t l = 0; l < info->layerCount; ++l) {
    const XrCompositionLayerBaseHeader* base = info->layers[l];
    if (l) line << ",";
    if (base->type != XR_TYPE_COMPOSITION_LAYER_PROJECTION) {
      line << "{\"type\":" << base->type << "}";
      continue;
    }
    const auto* p = reinterpret_cast<const XrCompositionLayerProjection*>(base);
    const auto space = r.spaces.count(reinterpret_cast<uintptr_t>(p->space)) ? r.spaces[reinterpret_cast<uintptr_t>(p->space)]
                                                                               : XR_REFERENCE_SPACE_TYPE_VIEW;
    line << "{\"type\":\"projection\",\"space\":\"" << (space == XR_REFERENCE_SPACE_TYPE_STAGE ? "stage" : "local")
         << "\",\"views\":[";
    for (uint32_t v = 0; v < p->viewCount; ++v) {
      const XrCompositionLayerProjectionView& view = p->views[v];
      Swapchain* s = swapchainOf(view.subImage.swapchain);
      if (v) line << ",";
      line << "{\"pose\":" << poseJson(view.pose) << ",\"fov\":[" << view.fov.angleLeft << "," << view.fov.angleRight
           << "," << view.fov.angleUp << "," << view.fov.angleDown << "],\"rect\":[" << view.subImage.imageRect.offset.x
           << "," << view.subImage.imageRect.offset.y << "," << view.subImage.imageRect.extent.width << ","
           << view.subImage.imageRect.extent.height << "],\"released\":" << (s ? s->lastReleased : -2) << "}";
      if (s && s->lastReleased >= 0 && !r.out.empty()) {
        // What the compositor would show: the released image's bytes (sRGB-encoded in an sRGB texture).
        // Read in the runtime's own context (EGL), after the application's commands have finished.
        std::vector<unsigned char> pixels(static_cast<std::size_t>(s->width) * s->height * 4);
        const GlFunctions& gl = r.gl;
        gl.finish();
        if (!inRuntimeContext([&] {
              gl.bindBuffer(GL_PIXEL_PACK_BUFFER, 0);
              gl.bindTexture(GL_TEXTURE_2D, s->textures[static_cast<std::size_t>(s->lastReleased)]);
              gl.pixelStorei(GL_PACK_ALIGNMENT, 1);
              gl.getTexImage(GL_TEXTURE_2D, 0, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
              gl.bindTexture(GL_TEXTURE_2D, 0);
            }))
          return XR_ERROR_RUNTIME_FAILURE;
        char name[64];
        std::snprintf(name, sizeof name, "/frame_%05lld_%s.rgba", static_cast<long long>(r.frame), v == 0 ? "left" : "right");
        std::ofstream(r.out + name, std::ios::binary).write(reinterpret_cast<const char*>(pixels.data()),
                                                             static_cast<std::streamsize>(pixels.size()));
      }
    }
    line << "]}";
  }
  line << "]}";
  if (!r.out.empty()) std::ofstream(r.out + "/frames.jsonl", std::ios::app) << line.str() << "\n";
  if (r.frame == r.script.lossAt) setState(XR_SESSION_STATE_LOSS_PENDING);
  if (r.frame == r.script.exitAt) {
    r.exitRequested = true;  // the user quit from the runtime's menu
    setState(XR_SESSION_STATE_STOPPING);
  }
  ++r.frame;
  return XR_SUCCESS;
}

XrResult XRAPI_CALL locateViews(XrSession, const XrViewLocateInfo* info, XrViewState* state, uint32_t cap, uint32_t* n,
                                XrView* views) {
  *n = 2;
  if (cap == 0) return XR_SUCCESS;
  if (cap < 2) return XR_ERROR_SIZE_INSUFFICIENT;
  const auto it = rt().spaces.find(reinterpret_cast<uintptr_t>(info->space));
  if (it == rt().spaces.end()) return XR_ERROR_HANDLE_INVALID;
  state->viewStateFlags = XR_VIEW_STATE_POSITION_VALID_BIT | XR_VIEW_STATE_ORIENTATION_VALID_BIT |
                          XR_VIEW_STATE_POSITION_TRACKED_BIT | XR_VIEW_STATE_ORIENTATION_TRACKED_BIT;
  for (int e = 0; e < 2; ++e) {
    views[e].pose = headIn(it->second);
    views[e].pose.position.x = (e == 0 ? -0.5f : 0.5f) * kIpd;
    views[e].fov = fovOf(e);
  }
  return XR_SUCCESS;
}

// ---- dispatch -------------------------------------------------------------------------------------------

XrResult XRAPI_CALL getInstanceProcAddr(XrInstance, const char* name, PFN_xrVoidFunction* function) {
  static const std::map<std::string, PFN_xrVoidFunction> table = {
#define MPSCAVE_ENTRY(xrName, fn) {#xrName, reinterpret_cast<PFN_xrVoidFunction>(fn)}
      MPSCAVE_ENTRY(xrGetInstanceProcAddr, getInstanceProcAddr),
      MPSCAVE_ENTRY(xrEnumerateInstanceExtensionProperties, enumerateInstanceExtensions),
      MPSCAVE_ENTRY(xrCreateInstance, createInstance),
      MPSCAVE_ENTRY(xrDestroyInstance, destroyInstance),
      MPSCAVE_ENTRY(xrGetInstanceProperties, getInstanceProperties),
      MPSCAVE_ENTRY(xrPollEvent, pollEvent),
      MPSCAVE_ENTRY(xrResultToString, resultToString),
      MPSCAVE_ENTRY(xrStructureTypeToString, structureTypeToString),
      MPSCAVE_ENTRY(xrGetSystem, getSystem),
      MPSCAVE_ENTRY(xrGetSystemProperties, getSystemProperties),
      MPSCAVE_ENTRY(xrEnumerateEnvironmentBlendModes, enumerateBlendModes),
      MPSCAVE_ENTRY(xrEnumerateViewConfigurations, enumerateViewConfigurations),
      MPSCAVE_ENTRY(xrEnumerateViewConfigurationViews, enumerateViewConfigurationViews),
      MPSCAVE_ENTRY(xrGetOpenGLGraphicsRequirementsKHR, getOpenGLGraphicsRequirements),
      MPSCAVE_ENTRY(xrStringToPath, stringToPath),
      MPSCAVE_ENTRY(xrPathToString, pathToString),
      MPSCAVE_ENTRY(xrCreateActionSet, createActionSet),
      MPSCAVE_ENTRY(xrDestroyActionSet, destroyActionSet),
      MPSCAVE_ENTRY(xrCreateAction, createAction),
      MPSCAVE_ENTRY(xrDestroyAction, destroyAction),
      MPSCAVE_ENTRY(xrSuggestInteractionProfileBindings, suggestBindings),
      MPSCAVE_ENTRY(xrAttachSessionActionSets, attachActionSets),
      MPSCAVE_ENTRY(xrSyncActions, syncActions),
      MPSCAVE_ENTRY(xrGetActionStateBoolean, getActionStateBoolean),
      MPSCAVE_ENTRY(xrGetActionStateVector2f, getActionStateVector2f),
      MPSCAVE_ENTRY(xrGetCurrentInteractionProfile, getCurrentInteractionProfile),
      MPSCAVE_ENTRY(xrCreateSession, createSession),
      MPSCAVE_ENTRY(xrDestroySession, destroySession),
      MPSCAVE_ENTRY(xrEnumerateReferenceSpaces, enumerateReferenceSpaces),
      MPSCAVE_ENTRY(xrCreateReferenceSpace, createReferenceSpace),
      MPSCAVE_ENTRY(xrCreateActionSpace, createActionSpace),
      MPSCAVE_ENTRY(xrDestroySpace, destroySpace),
      MPSCAVE_ENTRY(xrLocateSpace, locateSpace),
      MPSCAVE_ENTRY(xrEnumerateSwapchainFormats, enumerateSwapchainFormats),
      MPSCAVE_ENTRY(xrCreateSwapchain, createSwapchain),
      MPSCAVE_ENTRY(xrDestroySwapchain, destroySwapchain),
      MPSCAVE_ENTRY(xrEnumerateSwapchainImages, enumerateSwapchainImages),
      MPSCAVE_ENTRY(xrAcquireSwapchainImage, acquireSwapchainImage),
      MPSCAVE_ENTRY(xrWaitSwapchainImage, waitSwapchainImage),
      MPSCAVE_ENTRY(xrReleaseSwapchainImage, releaseSwapchainImage),
      MPSCAVE_ENTRY(xrBeginSession, beginSession),
      MPSCAVE_ENTRY(xrEndSession, endSession),
      MPSCAVE_ENTRY(xrRequestExitSession, requestExitSession),
      MPSCAVE_ENTRY(xrWaitFrame, waitFrame),
      MPSCAVE_ENTRY(xrBeginFrame, beginFrame),
      MPSCAVE_ENTRY(xrEndFrame, endFrame),
      MPSCAVE_ENTRY(xrLocateViews, locateViews),
#undef MPSCAVE_ENTRY
  };
  const auto it = table.find(name);
  if (it == table.end()) {
    *function = nullptr;
    return XR_ERROR_FUNCTION_UNSUPPORTED;
  }
  *function = it->second;
  return XR_SUCCESS;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) XrResult XRAPI_CALL
xrNegotiateLoaderRuntimeInterface(const XrNegotiateLoaderInfo* loader, XrNegotiateRuntimeRequest* request) {
  if (!loader || loader->structType != kStructLoaderInfo || loader->structSize != sizeof(XrNegotiateLoaderInfo) ||
      !request || request->structType != kStructRuntimeRequest || request->structSize != sizeof(XrNegotiateRuntimeRequest))
    return XR_ERROR_INITIALIZATION_FAILED;
  if (loader->minInterfaceVersion > 1 || loader->maxInterfaceVersion < 1) return XR_ERROR_INITIALIZATION_FAILED;
  // Stay loaded after the loader's dlclose, so that sanitizers can still name what this library allocated.
  Dl_info self{};
  if (dladdr(reinterpret_cast<void*>(&getInstanceProcAddr), &self) && self.dli_fname)
    dlopen(self.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
  request->runtimeInterfaceVersion = 1;
  request->runtimeApiVersion = XR_CURRENT_API_VERSION;
  request->getInstanceProcAddr = getInstanceProcAddr;
  return XR_SUCCESS;
}
