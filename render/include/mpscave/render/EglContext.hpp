#pragma once
// An OpenGL 4.5 core context without a display: EGL's surfaceless platform (Mesa), falling back to the
// device platform. The only place EGL is used; GL functions are loaded by libepoxy.

#include <memory>
#include <stdexcept>
#include <string>

namespace mpscave::render {

/// No usable EGL display or GL 4.5 context: the message names the EGL call and the reason, and what to try.
class GraphicsUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class EglContext {
 public:
  /// Creates the context and makes it current on the calling thread. Throws GraphicsUnavailable.
  static std::unique_ptr<EglContext> create();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  /// Makes the context current on the calling thread (it may be used by one thread at a time).
  void makeCurrent();
  /// The EGL handles (EGLDisplay, EGLConfig or null with EGL_KHR_no_config_context, EGLContext) and
  /// eglGetProcAddress, as opaque pointers: for an OpenXR runtime's EGL binding (XR_MNDX_egl_enable).
  struct NativeHandles {
    void* display = nullptr;
    void* config = nullptr;
    void* context = nullptr;
    void (*(*getProcAddress)(const char*))() = nullptr;
  };
  NativeHandles nativeHandles() const;
  /// "platform, GL_VENDOR, GL_RENDERER, GL_VERSION", e.g. for logs and summaries.
  const std::string& description() const { return description_; }
  int maxSamples() const { return maxSamples_; }

  struct Impl;  // EGL handles, defined in EglContext.cpp

 private:
  explicit EglContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::string description_;
  int maxSamples_ = 1;
};

}  // namespace mpscave::render
