// Desktop windows (run under Xvfb by ctest): an image shown in a window is what the window shows, pixel
// for pixel; other sizes are letterboxed; the renderer's EGL context and the window's take turns; the
// mouse (driven by xdotool through the X server's XTEST extension) turns and moves the viewer.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "mpscave/render/Camera.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/Renderer.hpp"
#include "mpscave/render/Window.hpp"

namespace mpscave::render {
namespace {

Image pattern(int w, int h) {
  Image im(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = im.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(4 * x);
      p[1] = static_cast<std::uint8_t>(5 * y);
      p[2] = static_cast<std::uint8_t>((x + y) % 2 ? 200 : 30);
      p[3] = 255;
    }
  return im;
}

TEST(Window, ShowsAnImagePixelForPixel) {
  WindowOptions o;
  o.width = 64;
  o.height = 48;
  o.title = "mpscave test";
  auto w = Window::open(o);
  ASSERT_EQ(w->size(), std::make_pair(64, 48));
  const Image im = pattern(64, 48);
  Image shown;
  w->show(im, &shown);
  EXPECT_EQ(compareImages(im, shown, 0).differing, 0u);
  EXPECT_FALSE(w->poll().close);
}

TEST(Window, OtherSizesAreLetterboxed) {
  WindowOptions o;
  o.width = 64;
  o.height = 48;
  auto w = Window::open(o);
  Image shown;
  w->show(pattern(24, 48), &shown);  // half as wide as the window's aspect: bars left and right
  EXPECT_EQ(shown.pixel(2, 24)[0], 0);
  EXPECT_EQ(shown.pixel(61, 24)[2], 0);
  EXPECT_EQ(shown.pixel(32, 24)[3], 255);
  EXPECT_GT(int(shown.pixel(32, 24)[2]) + shown.pixel(32, 24)[0], 0);  // the image in the middle
}

TEST(Window, RendererAndWindowTakeTurns) {
  auto context = EglContext::create();
  RenderSettings s;
  s.samples = 1;
  Renderer renderer(*context, s);
  renderer.setSceneMeshes({{"box", boxMesh({-0.5f, -0.5f, 0}, {0.5f, 0.5f, 1}), {0.8f, 0.3f, 0.2f}}});
  View v;
  v.view = lookAt({2, -3, 2}, {0, 0, 0.5f}, {0, 0, 1});
  v.projection = projectionFromTangents(symmetricTangents(0.9f, 4.0f / 3.0f), 0.05f, 50.0f);
  v.viewport = {0, 0, 64, 48};
  WindowOptions o;
  o.width = 64;
  o.height = 48;
  o.quadBuffer = true;  // not offered by Xvfb: a normal window instead
  auto w = Window::open(o);
  for (int frame = 0; frame < 3; ++frame) {
    const Image im = renderer.renderFrame({v}, {{64, 48}}).front();
    Image shown;
    w->show(im, &shown);
    EXPECT_EQ(compareImages(im, shown, 0).differing, 0u) << "frame " << frame;
  }
  if (!w->quadBuffered()) {
    EXPECT_THROW(w->showStereo(pattern(64, 48), pattern(64, 48)), std::logic_error);
  }
}

TEST(Window, MouseDragTurnsAndTheWheelMoves) {
  WindowOptions o;
  o.width = 200;
  o.height = 150;
  o.positioned = true;
  o.title = "mpscave mouse test";
  auto w = Window::open(o);
  w->show(pattern(200, 150));
  auto xdotool = [](const std::string& args) {
    return std::system(("xdotool " + args + " > /dev/null 2>&1").c_str());
  };
  auto settle = [&] {  // let the X server deliver the events
    WindowKeys k;
    for (int i = 0; i < 20; ++i) {
      const WindowKeys p = w->poll();
      k.dragTurn += p.dragTurn;
      k.wheelForward += p.wheelForward;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return k;
  };
  // No window manager under Xvfb: the pointer is put over the window's middle, which gets its events.
  ASSERT_EQ(xdotool("search --sync --name 'mpscave mouse test'"), 0) << "xdotool is missing, or the window";
  ASSERT_EQ(xdotool("mousemove --window $(xdotool search --name 'mpscave mouse test' | head -1) 100 75"), 0);
  settle();
  // Drag 40 pixels to the right with the left button held: a turn to the right (negative), 10 degrees.
  xdotool("mousedown 1");
  settle();
  xdotool("mousemove_relative -- 40 0");
  const WindowKeys drag = settle();
  xdotool("mouseup 1");
  settle();
  EXPECT_NEAR(drag.dragTurn, -10.0f, 0.5f);
  // Moving without the button turns nothing.
  xdotool("mousemove_relative -- -40 0");
  EXPECT_NEAR(settle().dragTurn, 0.0f, 1e-6f);
  // Two wheel steps away (button 4): 0.5 m forward; one toward you (button 5): back 0.25 m.
  xdotool("click 4 click 4");
  EXPECT_NEAR(settle().wheelForward, 0.5f, 1e-6f);
  xdotool("click 5");
  EXPECT_NEAR(settle().wheelForward, -0.25f, 1e-6f);
}

}  // namespace
}  // namespace mpscave::render
