// Rendered CAVE walls: a straight bar crossing from the front wall into the left wall is straight on each
// wall's image and meets at the shared edge; .pvx and JSON of the same CAVE render the same pixels.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>

#include "VrTestSupport.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/Renderer.hpp"
#include "mpscave/vr/Display.hpp"

namespace mpscave::vr {
namespace {

render::EglContext& context() {
  static std::unique_ptr<render::EglContext> c = render::EglContext::create();
  return *c;
}

/// Renders every view of the display (each into its own target) for one head pose, tracker = world.
std::vector<render::Image> renderDisplay(render::Renderer& renderer, const Display& d, const Pose& head,
                                         DisplayViews& views) {
  views = displayViews(d, head);
  const FrameViews rv = frameViews(d, views, Eigen::Matrix4f::Identity());
  return renderer.renderFrame(rv.views, rv.targets);
}

render::RenderSettings plainSettings() {
  render::RenderSettings s;
  s.up = Eigen::Vector3f::UnitY();  // tracker space is the world here
  s.ground = false;
  s.shadows = false;
  s.samples = 1;
  return s;
}

/// Centre row of the red bar in each column that shows it, and a least-squares line through them.
struct BarLine {
  int columns = 0;
  double slope = 0, offset = 0, worstResidual = 0;
  double at(double x) const { return slope * x + offset; }
};
BarLine fitBar(const render::Image& im) {
  std::vector<double> xs, ys;
  for (int x = 0; x < im.width; ++x) {
    double sum = 0, weight = 0;
    for (int y = 0; y < im.height; ++y) {
      const std::uint8_t* p = im.pixel(x, y);
      if (p[0] > 60 && p[0] > 2 * p[1] && p[0] > 2 * p[2]) {
        sum += y + 0.5;
        weight += 1;
      }
    }
    if (weight >= 2) {
      xs.push_back(x + 0.5);
      ys.push_back(sum / weight);
    }
  }
  BarLine line;
  line.columns = static_cast<int>(xs.size());
  if (xs.size() < 2) return line;
  const double n = static_cast<double>(xs.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    sx += xs[i];
    sy += ys[i];
    sxx += xs[i] * xs[i];
    sxy += xs[i] * ys[i];
  }
  line.slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  line.offset = (sy - line.slope * sx) / n;
  for (std::size_t i = 0; i < xs.size(); ++i)
    line.worstResidual = std::max(line.worstResidual, std::abs(ys[i] - line.at(xs[i])));
  return line;
}

TEST(CaveRender, AStraightBarIsStraightOnEachWallAndMeetsAtTheEdge) {
  Display d = loadDisplay(test::asset("cave4.json"));
  setStereoMode(d, StereoMode::Mono);
  for (auto& s : d.screens) s.width = s.height = 192;
  // A thin bar, turned so that it is parallel to neither wall, from in front of the front wall to beyond
  // the left wall.
  render::SceneMesh bar;
  bar.name = "bar";
  bar.colour = {0.9f, 0.02f, 0.02f};
  bar.mesh = render::boxMesh({-2.2f, -0.03f, -0.03f}, {2.2f, 0.03f, 0.03f});
  const Eigen::Matrix3f turn = (Eigen::AngleAxisf(0.1f, Eigen::Vector3f::UnitY()) *
                                Eigen::AngleAxisf(0.1f, Eigen::Vector3f::UnitZ())).toRotationMatrix();
  for (auto& p : bar.mesh.positions) p = turn * p + Eigen::Vector3f(-1.4f, 1.0f, -0.9f);
  for (auto& n : bar.mesh.normals) n = turn * n;
  render::Renderer renderer(context(), plainSettings());
  renderer.setSceneMeshes({bar});
  Pose head = defaultHeadPose();
  head.position = {0.35f, 1.45f, 0.4f};  // off-centre, so that the walls' frusta are asymmetric
  DisplayViews views;
  const auto images = renderDisplay(renderer, d, head, views);
  const render::Image* front = nullptr;
  const render::Image* left = nullptr;
  for (std::size_t i = 0; i < views.views.size(); ++i) {
    const std::string& name = d.screens[static_cast<std::size_t>(views.views[i].screen)].name;
    if (name == "front") front = &images[i];
    if (name == "left") left = &images[i];
  }
  ASSERT_TRUE(front && left);
  if (const char* dump = std::getenv("MPSCAVE_DUMP_SEAM")) {
    render::writePng(*front, std::string(dump) + "/front.png");
    render::writePng(*left, std::string(dump) + "/left.png");
  }
  const BarLine f = fitBar(*front), l = fitBar(*left);
  ASSERT_GT(f.columns, 30) << "the bar is not on the front wall";
  ASSERT_GT(l.columns, 30) << "the bar is not on the left wall";
  EXPECT_LT(f.worstResidual, 1.0) << "not straight on the front wall";
  EXPECT_LT(l.worstResidual, 1.0) << "not straight on the left wall";
  EXPECT_GT(std::abs(f.slope - l.slope), 0.05) << "the bar should bend at the corner (it is not parallel to a wall)";
  // The front wall's left edge (x = 0) is the left wall's right edge (x = width).
  EXPECT_NEAR(f.at(0.0), l.at(left->width), 1.5) << "the images do not meet at the shared edge";
}

TEST(CaveRender, PvxAndJsonRenderTheSamePixels) {
  render::SceneMesh box{"box", render::boxMesh({-0.4f, 0.8f, -1.0f}, {0.3f, 1.4f, -0.6f}), {0.2f, 0.6f, 0.3f}};
  render::Renderer renderer(context(), plainSettings());
  renderer.setSceneMeshes({box});
  Pose head = defaultHeadPose();
  head.position = {-0.3f, 1.7f, 0.5f};
  head.orientation = yawPitchRoll(20, 0, 0);
  std::vector<std::vector<render::Image>> results;
  for (const char* name : {"cave4.json", "cave4.pvx"}) {
    Display d = loadDisplay(test::asset(name));
    for (auto& s : d.screens) s.width = s.height = 64;
    DisplayViews views;
    results.push_back(renderDisplay(renderer, d, head, views));
  }
  ASSERT_EQ(results[0].size(), 8u);
  ASSERT_EQ(results[1].size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(render::compareImages(results[0][i], results[1][i], 0).differing, 0u);
}

}  // namespace
}  // namespace mpscave::vr
