#pragma once
// A desktop window (GLFW; needs an X display, e.g. Xvfb) that shows the images the renderer made: scaled
// to fit with their aspect kept, or into the left and right back buffers of a quad-buffered window. The
// only place GLFW is used. The window has its own GL context, released after every call, so the
// renderer's EGL context can be made current in between.

#include <cstdint>
#include <memory>
#include <string>

#include "mpscave/render/GlContext.hpp"
#include "mpscave/render/Image.hpp"

namespace mpscave::render {

struct WindowOptions {
  std::string title = "mpscave";
  int width = 1280, height = 720;
  bool positioned = false;  ///< place the window at x, y (screen pixels) instead of where the system likes
  int x = 0, y = 0;
  int monitor = 0;          ///< fullscreen: which monitor
  bool fullscreen = false;
  bool quadBuffer = false;  ///< ask for a stereo (quad-buffered) framebuffer; falls back to a normal one
};

/// Keys the viewer uses: WASD move, Q/E turn, arrow keys move the simulated head, Escape closes; the mouse:
/// dragging with the left button held turns, the wheel moves forward and back.
struct WindowKeys {
  float forward = 0, right = 0, turn = 0;  ///< -1..1 (turn: left positive)
  float headRight = 0, headForward = 0;    ///< -1..1
  float dragTurn = 0;                      ///< degrees since the last poll (left positive): 0.25 per pixel dragged
  float wheelForward = 0;                  ///< metres since the last poll: 0.25 per wheel step away from you
  bool close = false;
};

class Window {
 public:
  /// Throws GraphicsUnavailable when there is no X display or no window can be made.
  static std::unique_ptr<Window> open(const WindowOptions& options);
  /// Whether windows can be opened here (glfw reaches an X display); `why` says why not.
  static bool available(std::string& why);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  bool quadBuffered() const { return quadBuffered_; }
  bool closeRequested() const;
  /// The drawable size in pixels.
  std::pair<int, int> size() const;

  /// Shows one image, scaled to fit (letterboxed). With `capture`, what the window shows is read back.
  void show(const Image& image, Image* capture = nullptr);
  /// Quad-buffered windows only: the eyes into GL_BACK_LEFT and GL_BACK_RIGHT, swapped together.
  void showStereo(const Image& left, const Image& right);
  /// Handles window events and reads the keys.
  WindowKeys poll();

  struct Impl;

 private:
  explicit Window(std::unique_ptr<Impl> impl, bool quadBuffered);
  void draw(const Image& image, unsigned buffer);
  std::unique_ptr<Impl> impl_;
  bool quadBuffered_ = false;
};

/// An OpenGL 4.5 core context through GLX on the X display (a hidden GLFW window with the native context
/// API), for OpenXR runtimes without an EGL binding (SteamVR), which take GLX handles. The renderer draws
/// with it like with an EglContext. Throws GraphicsUnavailable without an X display or GLX 4.5.
class GlxContext final : public GlContext {
 public:
  static std::unique_ptr<GlxContext> create();
  ~GlxContext() override;
  GlxContext(const GlxContext&) = delete;
  GlxContext& operator=(const GlxContext&) = delete;

  void makeCurrent() override;
  const std::string& description() const override { return description_; }
  int maxSamples() const override { return maxSamples_; }

  /// Display*, the visual id, GLXFBConfig, GLXDrawable and GLXContext as opaque values (XR_KHR_opengl_enable's
  /// Xlib binding).
  struct NativeHandles {
    void* xDisplay = nullptr;
    std::uint32_t visualId = 0;
    void* fbConfig = nullptr;
    unsigned long drawable = 0;
    void* context = nullptr;
  };
  NativeHandles nativeHandles() const { return handles_; }

  struct Impl;

 private:
  explicit GlxContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  NativeHandles handles_;
  std::string description_;
  int maxSamples_ = 1;
};

}  // namespace mpscave::render
