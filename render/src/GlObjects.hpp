#pragma once
// Move-only owners of GL object names (internal to render/src). Every GL object the renderer makes is
// held by one of these and deleted when it goes; the context must be current.

#include <epoxy/gl.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace mpscave::render::gl {

enum class Kind { Buffer, VertexArray, Texture, Framebuffer, Renderbuffer, Program, Shader };

class Object {
 public:
  Object() = default;
  Object(Kind kind, GLuint name) : kind_(kind), name_(name) {}
  ~Object() { release(); }
  Object(Object&& o) noexcept : kind_(o.kind_), name_(std::exchange(o.name_, 0)) {}
  Object& operator=(Object&& o) noexcept {
    if (this != &o) {
      release();
      kind_ = o.kind_;
      name_ = std::exchange(o.name_, 0);
    }
    return *this;
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;

  GLuint get() const { return name_; }
  explicit operator bool() const { return name_ != 0; }

 private:
  void release() {
    if (!name_) return;
    switch (kind_) {
      case Kind::Buffer:
        glDeleteBuffers(1, &name_);
        break;
      case Kind::VertexArray:
        glDeleteVertexArrays(1, &name_);
        break;
      case Kind::Texture:
        glDeleteTextures(1, &name_);
        break;
      case Kind::Framebuffer:
        glDeleteFramebuffers(1, &name_);
        break;
      case Kind::Renderbuffer:
        glDeleteRenderbuffers(1, &name_);
        break;
      case Kind::Program:
        glDeleteProgram(name_);
        break;
      case Kind::Shader:
        glDeleteShader(name_);
        break;
    }
    name_ = 0;
  }
  Kind kind_ = Kind::Buffer;
  GLuint name_ = 0;
};

inline Object buffer() {
  GLuint n = 0;
  glCreateBuffers(1, &n);
  return {Kind::Buffer, n};
}
inline Object vertexArray() {
  GLuint n = 0;
  glCreateVertexArrays(1, &n);
  return {Kind::VertexArray, n};
}
inline Object texture(GLenum target) {
  GLuint n = 0;
  glCreateTextures(target, 1, &n);
  return {Kind::Texture, n};
}
inline Object framebuffer() {
  GLuint n = 0;
  glCreateFramebuffers(1, &n);
  return {Kind::Framebuffer, n};
}
inline Object renderbuffer() {
  GLuint n = 0;
  glCreateRenderbuffers(1, &n);
  return {Kind::Renderbuffer, n};
}

/// Throws naming `what` when the GL error flag is set.
inline void check(const char* what) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR)
    throw std::runtime_error(std::string("OpenGL error ") + std::to_string(e) + " in " + what);
}

}  // namespace mpscave::render::gl
