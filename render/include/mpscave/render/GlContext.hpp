#pragma once
// What the renderer draws with: an OpenGL 4.5 core context it can make current on its thread. EGL
// (EglContext: off-screen, the default) or GLX on an X display (GlxContext, Window.hpp: for OpenXR
// runtimes that only take GLX handles).

#include <string>

namespace mpscave::render {

class GlContext {
 public:
  virtual ~GlContext() = default;
  /// Makes the context current on the calling thread (it may be used by one thread at a time).
  virtual void makeCurrent() = 0;
  /// "platform, GL_VENDOR, GL_RENDERER, GL_VERSION", e.g. for logs and summaries.
  virtual const std::string& description() const = 0;
  virtual int maxSamples() const = 0;
};

}  // namespace mpscave::render
