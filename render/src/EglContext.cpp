// EGL without a display: Mesa's surfaceless platform first, then the device platform, each tried in turn;
// a config-less OpenGL 4.5 core context with no surface (rendering goes to framebuffer objects).
// The only translation unit that calls EGL.

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <string>
#include <vector>

#include "mpscave/render/EglContext.hpp"

#include "KeepDriversLoaded.hpp"

namespace mpscave::render {

struct EglContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLConfig config = nullptr;
  std::string platform;
  ~Impl() {
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    eglTerminate(display);
  }
};

namespace {

std::string eglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error " + std::to_string(e);
  }
}

bool hasExtension(const char* list, const std::string& name) {
  if (!list) return false;
  const std::string all = std::string(" ") + list + " ";
  return all.find(" " + name + " ") != std::string::npos;
}

/// Initialises `display` and creates a current GL 4.5 core context; on failure returns why.
std::string tryDisplay(EglContext::Impl& impl, EGLDisplay display, const std::string& platform) {
  if (display == EGL_NO_DISPLAY)
    return platform + ": eglGetPlatformDisplayEXT gave no display (" + eglErrorName(eglGetError()) + ")";
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor))
    return platform + ": eglInitialize failed (" + eglErrorName(eglGetError()) + ")";
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  auto fail = [&](const std::string& why) {
    eglTerminate(display);
    return platform + ": " + why;
  };
  if (!hasExtension(extensions, "EGL_KHR_surfaceless_context")) return fail("no EGL_KHR_surfaceless_context");
  if (!eglBindAPI(EGL_OPENGL_API))
    return fail("eglBindAPI(EGL_OPENGL_API) failed (" + eglErrorName(eglGetError()) + ")");
  EGLConfig config = nullptr;
  if (!hasExtension(extensions, "EGL_KHR_no_config_context")) {
    const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLint count = 0;
    if (!eglChooseConfig(display, want, &config, 1, &count) || count == 0)
      return fail("no OpenGL-capable EGLConfig");
  }
  const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                               4,
                               EGL_CONTEXT_MINOR_VERSION,
                               5,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
  if (context == EGL_NO_CONTEXT)
    return fail("eglCreateContext(OpenGL 4.5 core) failed (" + eglErrorName(eglGetError()) + ")");
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    eglDestroyContext(display, context);
    return fail("eglMakeCurrent without a surface failed (" + eglErrorName(eglGetError()) + ")");
  }
  keepGraphicsDriversLoaded();
  impl.display = display;
  impl.context = context;
  impl.config = config;
  impl.platform = platform + " (EGL " + std::to_string(major) + "." + std::to_string(minor) + ")";
  return {};
}

}  // namespace

std::unique_ptr<EglContext> EglContext::create() {
  auto impl = std::make_unique<Impl>();
  std::vector<std::string> attempts;
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client) {
    throw GraphicsUnavailable(
        "no usable EGL: eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS) failed (no EGL vendor library "
        "found?). "
        "Install Mesa's EGL (apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) or a GPU driver.");
  }
  const bool platformBase = hasExtension(client, "EGL_EXT_platform_base");
  if (platformBase && hasExtension(client, "EGL_MESA_platform_surfaceless")) {
    const std::string why = tryDisplay(
        *impl, eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
        "surfaceless");
    if (why.empty()) return std::unique_ptr<EglContext>(new EglContext(std::move(impl)));
    attempts.push_back(why);
  } else {
    attempts.push_back("surfaceless: EGL_MESA_platform_surfaceless not offered");
  }
  if (platformBase && hasExtension(client, "EGL_EXT_platform_device") &&
      hasExtension(client, "EGL_EXT_device_enumeration")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (eglQueryDevicesEXT(16, devices, &count)) {
      for (EGLint d = 0; d < count; ++d) {
        const std::string why =
            tryDisplay(*impl, eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[d], nullptr),
                       "device " + std::to_string(d));
        if (why.empty()) return std::unique_ptr<EglContext>(new EglContext(std::move(impl)));
        attempts.push_back(why);
      }
      if (count == 0) attempts.push_back("device: eglQueryDevicesEXT found no devices");
    } else {
      attempts.push_back("device: eglQueryDevicesEXT failed (" + eglErrorName(eglGetError()) + ")");
    }
  } else {
    attempts.push_back("device: EGL_EXT_platform_device not offered");
  }
  std::string message = "no usable EGL display for an OpenGL 4.5 core context:";
  for (const auto& a : attempts) message += "\n  " + a;
  message += "\nWithout a GPU, Mesa's llvmpipe provides one (apt-get install libegl-mesa0 libgl1-mesa-dri).";
  throw GraphicsUnavailable(message);
}

EglContext::EglContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
  auto text = [](GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  description_ =
      impl_->platform + ", " + text(GL_VENDOR) + ", " + text(GL_RENDERER) + ", " + text(GL_VERSION);
  GLint samples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &samples);
  maxSamples_ = samples;
}

EglContext::~EglContext() = default;

EglContext::NativeHandles EglContext::nativeHandles() const {
  NativeHandles h;
  h.display = impl_->display;
  h.config = impl_->config;
  h.context = impl_->context;
  // With libepoxy, eglGetProcAddress names a function-pointer variable (epoxy_eglGetProcAddress): its
  // value is the function; its address would be data, which a runtime calling it jumps into.
  h.getProcAddress = eglGetProcAddress;  // no cast: &eglGetProcAddress would not compile
  return h;
}

void EglContext::makeCurrent() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw GraphicsUnavailable("eglMakeCurrent failed (" + eglErrorName(eglGetError()) + ")");
}

}  // namespace mpscave::render
