// Stereo packing, the unfolded CAVE layout and the files an off-screen frame writes.

#include <gtest/gtest.h>

#include "VrTestSupport.hpp"
#include "mpscave/vr/Offscreen.hpp"

namespace mpscave::vr {
namespace {

render::Image filled(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  render::Image im(w, h);
  for (std::size_t i = 0; i < im.rgba.size(); i += 4) {
    im.rgba[i] = r;
    im.rgba[i + 1] = g;
    im.rgba[i + 2] = b;
    im.rgba[i + 3] = 255;
  }
  return im;
}

TEST(Offscreen, PackingModesPlaceTheEyes) {
  const render::Image l = filled(4, 3, 200, 10, 10), r = filled(4, 3, 10, 100, 150);
  const render::Image sbs = sideBySide(l, r);
  EXPECT_EQ(sbs.width, 8);
  EXPECT_EQ(sbs.pixel(0, 0)[0], 200);
  EXPECT_EQ(sbs.pixel(7, 2)[2], 150);
  const render::Image tb = topBottom(l, r);
  EXPECT_EQ(tb.height, 6);
  EXPECT_EQ(tb.pixel(0, 5)[1], 100);
  const render::Image a = anaglyph(l, r);
  EXPECT_EQ(a.pixel(1, 1)[0], static_cast<int>(0.299f * 200 + 0.587f * 10 + 0.114f * 10 + 0.5f));  // left's luminance
  EXPECT_EQ(a.pixel(1, 1)[1], 100);  // right's green and blue
  EXPECT_EQ(a.pixel(1, 1)[2], 150);
  EXPECT_THROW(sideBySide(l, filled(5, 3, 0, 0, 0)), std::invalid_argument);
}

TEST(Offscreen, ACubeCaveUnfoldsIntoACross) {
  const Display d = loadDisplay(test::asset("cave5.json"));
  const UnfoldedLayout layout = unfoldWalls(d);
  ASSERT_EQ(layout.walls.size(), 5u);
  auto wall = [&](const std::string& name) {
    for (const auto& w : layout.walls)
      if (d.screens[static_cast<std::size_t>(w.screen)].name == name) return w;
    ADD_FAILURE() << name;
    return UnfoldedWall{};
  };
  // The front wall spans [0, 3] x [0, 3]; the others fold out around it, none mirrored.
  const UnfoldedWall front = wall("front"), left = wall("left"), right = wall("right"), floor = wall("floor"),
                     ceiling = wall("ceiling");
  EXPECT_TRUE(front.lowerLeft.isApprox(Eigen::Vector2f(0, 0)));
  EXPECT_TRUE(left.lowerRight.isApprox(Eigen::Vector2f(0, 0), 1e-5f));
  EXPECT_TRUE(left.lowerLeft.isApprox(Eigen::Vector2f(-3, 0), 1e-5f));
  EXPECT_TRUE(right.lowerLeft.isApprox(Eigen::Vector2f(3, 0), 1e-5f));
  EXPECT_TRUE(right.lowerRight.isApprox(Eigen::Vector2f(6, 0), 1e-5f));
  EXPECT_TRUE(floor.upperLeft.isApprox(Eigen::Vector2f(0, 0), 1e-5f));
  EXPECT_TRUE(floor.lowerLeft.isApprox(Eigen::Vector2f(0, -3), 1e-5f));
  EXPECT_TRUE(ceiling.lowerLeft.isApprox(Eigen::Vector2f(0, 3), 1e-5f));
  EXPECT_TRUE(ceiling.upperLeft.isApprox(Eigen::Vector2f(0, 6), 1e-5f));
  EXPECT_TRUE(layout.min.isApprox(Eigen::Vector2f(-3, -3)));
  EXPECT_TRUE(layout.max.isApprox(Eigen::Vector2f(6, 6)));

  // Drawn: each wall's colour lands in its arm of the cross; the corners of the cross stay dark.
  std::vector<render::Image> images;
  for (int i = 0; i < 5; ++i) images.push_back(filled(30, 30, static_cast<std::uint8_t>(40 * (i + 1)), 0, 0));
  std::vector<const render::Image*> ptrs;
  for (const auto& im : images) ptrs.push_back(&im);
  const render::Image cross = drawUnfolded(layout, ptrs);
  ASSERT_EQ(cross.width, 90);  // 10 pixels per metre, like the walls
  ASSERT_EQ(cross.height, 90);
  EXPECT_EQ(cross.pixel(45, 45)[0], 40);  // front (screen 0) in the middle
  EXPECT_EQ(cross.pixel(15, 45)[0], 80);  // left
  EXPECT_EQ(cross.pixel(75, 45)[0], 120); // right
  EXPECT_EQ(cross.pixel(45, 75)[0], 160); // floor below
  EXPECT_EQ(cross.pixel(45, 15)[0], 200); // ceiling above
  EXPECT_EQ(cross.pixel(5, 5)[0], 24);    // background
}

TEST(Offscreen, AFrameWritesEveryWallsEyesThePackedImagesAndTheUnfoldedCave) {
  Display d = loadDisplay(test::asset("cave4.json"));
  for (auto& s : d.screens) s.width = s.height = 8;
  d.screens[1].stereo = StereoMode::SideBySide;
  d.screens[2].stereo = StereoMode::FrameSequential;
  d.screens[3].stereo = StereoMode::Anaglyph;
  Pose head = defaultHeadPose();
  head.position.x() = -1.55f;  // the left wall is behind the eyes: written black
  const DisplayViews views = displayViews(d, head);
  std::vector<render::Image> images(views.views.size(), filled(8, 8, 90, 90, 90));
  const auto dir = test::scratch("writer");
  OffscreenWriter writer(d, dir.string());
  const auto files = writer.write(3, views, images);
  for (const char* name : {"front_left_00003.png", "front_right_00003.png", "left_left_00003.png",
                           "left_side-by-side_00003.png", "right_sequential_00006.png", "right_sequential_00007.png",
                           "floor_anaglyph_00003.png", "unfolded_left_00003.png", "unfolded_right_00003.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
  }
  EXPECT_EQ(render::readPng((dir / "left_side-by-side_00003.png").string()).width, 16);
  EXPECT_EQ(render::readPng((dir / "left_left_00003.png").string()).pixel(4, 4)[0], 0);  // skipped: black
  EXPECT_EQ(render::readPng((dir / "front_left_00003.png").string()).pixel(4, 4)[0], 90);
}

TEST(Offscreen, FileNamesFillThePattern) {
  Screen s;
  s.name = "front";
  EXPECT_EQ(outputFileName(s, "left", 12), "front_left_00012.png");
  s.filePattern = "cave-{eye}-{frame}-{wall}.png";
  EXPECT_EQ(outputFileName(s, "right", 0), "cave-right-00000-front.png");
}

}  // namespace
}  // namespace mpscave::vr
