#include "mpscave/render/Window.hpp"

#include <epoxy/gl.h>
#include <epoxy/glx.h>
// GLFW after epoxy: epoxy provides the GL and GLX declarations (its guards keep GL/glx.h out).
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#define GLFW_EXPOSE_NATIVE_X11
#define GLFW_EXPOSE_NATIVE_GLX
#include <GLFW/glfw3native.h>

#include <cstdlib>
#include <mutex>

#include "KeepDriversLoaded.hpp"
#include "mpscave/render/EglContext.hpp"

namespace mpscave::render {

namespace {

std::string lastGlfwError() {
  const char* text = nullptr;
  const int code = glfwGetError(&text);
  return code == GLFW_NO_ERROR ? std::string("no reason given") : std::string(text ? text : "unknown");
}

/// glfwInit once per process; glfwTerminate at exit.
void initialiseGlfw() {
  static std::once_flag once;
  static bool ok = false;
  static std::string why;
  std::call_once(once, [] {
    ok = glfwInit() == GLFW_TRUE;
    if (!ok) why = lastGlfwError();
    else std::atexit(glfwTerminate);
  });
  if (!ok) {
    const char* display = std::getenv("DISPLAY");
    throw GraphicsUnavailable("no window: glfwInit failed (" + why + "); DISPLAY is " +
                              (display ? std::string("\"") + display + "\"" : std::string("unset")) +
                              ". Run under an X server (xvfb-run for headless machines) or use the off-screen output.");
  }
}

/// Makes the window's context current for the scope and releases it after (the renderer's EGL context
/// is made current by the renderer itself).
class CurrentContext {
 public:
  explicit CurrentContext(GLFWwindow* w) { glfwMakeContextCurrent(w); }
  ~CurrentContext() { glfwMakeContextCurrent(nullptr); }
  CurrentContext(const CurrentContext&) = delete;
  CurrentContext& operator=(const CurrentContext&) = delete;
};

}  // namespace

bool Window::available(std::string& why) {
  try {
    initialiseGlfw();
    return true;
  } catch (const GraphicsUnavailable& e) {
    why = e.what();
    return false;
  }
}

struct Window::Impl {
  GLFWwindow* window = nullptr;
  GLuint texture = 0, framebuffer = 0;
  int textureWidth = 0, textureHeight = 0;
  double lastX = 0, lastY = 0;  // cursor at the last poll
  bool dragging = false;
  double wheel = 0;  // scroll steps since the last poll
};

std::unique_ptr<Window> Window::open(const WindowOptions& o) {
  initialiseGlfw();
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);  // EGL like the renderer's context
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, GLFW_TRUE);
  GLFWmonitor* monitor = nullptr;
  if (o.fullscreen) {
    int count = 0;
    GLFWmonitor** monitors = glfwGetMonitors(&count);
    if (count > 0) monitor = monitors[o.monitor < count ? o.monitor : 0];
  }
  auto create = [&](bool stereo) {
    glfwWindowHint(GLFW_STEREO, stereo ? GLFW_TRUE : GLFW_FALSE);
    return glfwCreateWindow(o.width, o.height, o.title.c_str(), monitor, nullptr);
  };
  bool quad = false;
  GLFWwindow* w = nullptr;
  if (o.quadBuffer) {
    w = create(true);
    quad = w != nullptr;
  }
  if (!w) w = create(false);
  if (!w) throw GraphicsUnavailable("no window: glfwCreateWindow(" + std::to_string(o.width) + "x" +
                                    std::to_string(o.height) + ") failed: " + lastGlfwError());
  keepGraphicsDriversLoaded();
  if (o.positioned && !o.fullscreen) glfwSetWindowPos(w, o.x, o.y);
  auto impl = std::make_unique<Impl>();
  impl->window = w;
  glfwSetWindowUserPointer(w, impl.get());
  glfwSetScrollCallback(w, [](GLFWwindow* window, double, double y) {
    static_cast<Impl*>(glfwGetWindowUserPointer(window))->wheel += y;
  });
  {
    CurrentContext current(w);
    glfwSwapInterval(1);
    glGenTextures(1, &impl->texture);
    glGenFramebuffers(1, &impl->framebuffer);
  }
  return std::unique_ptr<Window>(new Window(std::move(impl), quad));
}

Window::Window(std::unique_ptr<Impl> impl, bool quadBuffered) : impl_(std::move(impl)), quadBuffered_(quadBuffered) {}

Window::~Window() {
  {
    CurrentContext current(impl_->window);
    glDeleteFramebuffers(1, &impl_->framebuffer);
    glDeleteTextures(1, &impl_->texture);
  }
  glfwDestroyWindow(impl_->window);
}

bool Window::closeRequested() const { return glfwWindowShouldClose(impl_->window) == GLFW_TRUE; }

std::pair<int, int> Window::size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return {w, h};
}

void Window::draw(const Image& image, unsigned buffer) {
  Impl& r = *impl_;
  if (image.width != r.textureWidth || image.height != r.textureHeight) {
    glBindTexture(GL_TEXTURE_2D, r.texture);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r.framebuffer);
    glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r.texture, 0);
    r.textureWidth = image.width;
    r.textureHeight = image.height;
  }
  glBindTexture(GL_TEXTURE_2D, r.texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, image.width, image.height, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
  const auto [w, h] = size();
  // Fit, aspect kept, centred; the image's rows run top to bottom, GL's bottom to top: flip in the blit.
  const double scale = std::min(static_cast<double>(w) / image.width, static_cast<double>(h) / image.height);
  const int dw = static_cast<int>(image.width * scale + 0.5), dh = static_cast<int>(image.height * scale + 0.5);
  const int dx = (w - dw) / 2, dy = (h - dh) / 2;
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glDrawBuffer(buffer);
  glViewport(0, 0, w, h);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, r.framebuffer);
  glBlitFramebuffer(0, image.height, image.width, 0, dx, dy, dx + dw, dy + dh, GL_COLOR_BUFFER_BIT,
                    dw == image.width && dh == image.height ? GL_NEAREST : GL_LINEAR);
}

void Window::show(const Image& image, Image* capture) {
  CurrentContext current(impl_->window);
  draw(image, quadBuffered_ ? GL_BACK_LEFT : GL_BACK);
  if (quadBuffered_) draw(image, GL_BACK_RIGHT);
  if (capture) {
    const auto [w, h] = size();
    Image out(w, h);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(quadBuffered_ ? GL_BACK_LEFT : GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
    for (int y = 0; y < h / 2; ++y)  // GL's rows bottom up -> top down
      std::swap_ranges(out.pixel(0, y), out.pixel(0, y) + 4 * w, out.pixel(0, h - 1 - y));
    *capture = std::move(out);
  }
  glfwSwapBuffers(impl_->window);
}

void Window::showStereo(const Image& left, const Image& right) {
  if (!quadBuffered_) throw std::logic_error("Window::showStereo: the window is not quad-buffered");
  CurrentContext current(impl_->window);
  draw(left, GL_BACK_LEFT);
  draw(right, GL_BACK_RIGHT);
  glfwSwapBuffers(impl_->window);
}

WindowKeys Window::poll() {
  glfwPollEvents();
  GLFWwindow* w = impl_->window;
  auto key = [&](int k) { return glfwGetKey(w, k) == GLFW_PRESS ? 1.0f : 0.0f; };
  WindowKeys k;
  k.forward = key(GLFW_KEY_W) - key(GLFW_KEY_S);
  k.right = key(GLFW_KEY_D) - key(GLFW_KEY_A);
  k.turn = key(GLFW_KEY_Q) - key(GLFW_KEY_E);
  k.headRight = key(GLFW_KEY_RIGHT) - key(GLFW_KEY_LEFT);
  k.headForward = key(GLFW_KEY_UP) - key(GLFW_KEY_DOWN);
  k.close = key(GLFW_KEY_ESCAPE) > 0 || closeRequested();
  Impl& m = *impl_;
  double x = 0, y = 0;
  glfwGetCursorPos(w, &x, &y);
  const bool held = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  if (held && m.dragging) k.dragTurn = static_cast<float>(-(x - m.lastX) * 0.25);  // drag right: turn right
  m.dragging = held;
  m.lastX = x;
  m.lastY = y;
  k.wheelForward = static_cast<float>(m.wheel * 0.25);
  m.wheel = 0;
  return k;
}

struct GlxContext::Impl {
  GLFWwindow* window = nullptr;
  ~Impl() {
    if (window) glfwDestroyWindow(window);
  }
};

GlxContext::GlxContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GlxContext::~GlxContext() = default;

std::unique_ptr<GlxContext> GlxContext::create() {
  initialiseGlfw();
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_NATIVE_CONTEXT_API);  // GLX on X11
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  auto impl = std::make_unique<Impl>();
  impl->window = glfwCreateWindow(16, 16, "mpscave (GLX context)", nullptr, nullptr);
  if (!impl->window)
    throw GraphicsUnavailable("no GLX context: glfwCreateWindow with an OpenGL 4.5 core GLX context failed (" +
                              lastGlfwError() + ")");
  keepGraphicsDriversLoaded();
  std::unique_ptr<GlxContext> c(new GlxContext(std::move(impl)));
  GLFWwindow* w = c->impl_->window;
  glfwMakeContextCurrent(w);
  Display* display = glfwGetX11Display();
  GLXContext context = glfwGetGLXContext(w);
  int fbConfigId = 0, screen = 0;
  glXQueryContext(display, context, GLX_FBCONFIG_ID, &fbConfigId);
  glXQueryContext(display, context, GLX_SCREEN, &screen);
  const int wanted[] = {GLX_FBCONFIG_ID, fbConfigId, None};
  int count = 0;
  GLXFBConfig* configs = glXChooseFBConfig(display, screen, wanted, &count);
  if (!configs || count < 1) throw GraphicsUnavailable("no GLX context: its GLXFBConfig " + std::to_string(fbConfigId) + " was not found");
  GLXFBConfig config = configs[0];
  XFree(configs);
  int visual = 0;
  glXGetFBConfigAttrib(display, config, GLX_VISUAL_ID, &visual);
  c->handles_.xDisplay = display;
  c->handles_.visualId = static_cast<std::uint32_t>(visual);
  c->handles_.fbConfig = config;
  c->handles_.drawable = glXGetCurrentDrawable();
  c->handles_.context = context;
  glGetIntegerv(GL_MAX_SAMPLES, &c->maxSamples_);
  c->description_ = std::string("GLX (X display ") + DisplayString(display) + "), " +
                    reinterpret_cast<const char*>(glGetString(GL_VENDOR)) + ", " +
                    reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + ", " +
                    reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return c;
}

void GlxContext::makeCurrent() { glfwMakeContextCurrent(impl_->window); }

}  // namespace mpscave::render
