#pragma once
// An OpenGL 4.5 core context without a display: EGL's surfaceless platform (Mesa), falling back to the
// device platform. The only place EGL is used; GL functions are loaded by libepoxy.

#include <memory>
#include <stdexcept>
#include <string>

#include "mpscave/render/GlContext.hpp"

namespace mpscave::render {

/// No usable EGL display or GL 4.5 context: the message names the EGL call and the reason, and what to try.
class GraphicsUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class EglContext final : public GlContext {
 public:
  /// Creates the context and makes it current on the calling thread. Throws GraphicsUnavailable.
  static std::unique_ptr<EglContext> create();
  ~EglContext() override;
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void makeCurrent() override;
  /// The EGL handles (EGLDisplay, EGLConfig or null with EGL_KHR_no_config_context, EGLContext) and
  /// eglGetProcAddress, as opaque pointers: for an OpenXR runtime's EGL binding (XR_MNDX_egl_enable).
  struct NativeHandles {
    void* display = nullptr;
    void* config = nullptr;
    void* context = nullptr;
    void (*(*getProcAddress)(const char*))() = nullptr;
  };
  NativeHandles nativeHandles() const;
  const std::string& description() const override { return description_; }
  int maxSamples() const override { return maxSamples_; }

  struct Impl;  // EGL handles, defined in EglContext.cpp

 private:
  explicit EglContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::string description_;
  int maxSamples_ = 1;
};

}  // namespace mpscave::render
