// The off-screen renderer on whatever EGL gives (llvmpipe in CI): golden images of a lit box, water over a
// checkered floor and a particle view; geometry checks that need no golden (a world point on its pixel,
// an off-axis frustum's sub-rectangle); the refraction visibly moving the checker.
//
// Goldens live in tests/render/golden/. MPSCAVE_UPDATE_GOLDENS=1 (scripts/update-goldens) rewrites them on
// purpose; on a mismatch the test writes the rendered and difference images next to the test binary.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "mpscave/render/Camera.hpp"
#include "mpscave/render/EglContext.hpp"
#include "mpscave/render/Image.hpp"
#include "mpscave/render/Renderer.hpp"

namespace mpscave::render {
namespace {

namespace fs = std::filesystem;
constexpr int kSize = 256;

/// One context for the whole test binary (creating contexts is slow on llvmpipe).
EglContext& context() {
  static std::unique_ptr<EglContext> c = EglContext::create();
  return *c;
}

View cameraView(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, float fovDegrees = 50.0f,
                Eigen::Vector3f up = Eigen::Vector3f::UnitZ(), int size = kSize) {
  View v;
  v.view = lookAt(eye, target, up);
  v.projection =
      projectionFromTangents(symmetricTangents(fovDegrees * 3.14159265f / 180.0f, 1.0f), 0.05f, 50.0f);
  v.viewport = {0, 0, size, size};
  return v;
}

Image renderOne(Renderer& r, const View& v, int size = kSize) {
  return r.renderFrame({v}, {{size, size}}).front();
}

/// Compares with the named golden (tolerance 6 per channel, at most 0.5 % of pixels off), or rewrites it.
void expectMatchesGolden(const Image& image, const std::string& name) {
  const std::string golden = std::string(MPSCAVE_GOLDEN_DIR) + "/" + name + ".png";
  if (const char* update = std::getenv("MPSCAVE_UPDATE_GOLDENS"); update && std::string(update) == "1") {
    writePng(image, golden);
    std::printf("rewrote %s\n", golden.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; scripts/update-goldens makes it";
  const ImageComparison c = compareImages(image, readPng(golden), 6);
  ASSERT_TRUE(c.sameSize) << name << ": size differs from the golden";
  if (c.differingFraction > 0.005) {
    const std::string out = fs::current_path().string() + "/" + name;
    writePng(image, out + ".rendered.png");
    writePng(c.difference, out + ".difference.png");
    ADD_FAILURE() << name << ": " << c.differing << " pixels (" << 100.0 * c.differingFraction
                  << " %) differ by more than 6, largest difference " << c.maxDifference << "; wrote " << out
                  << ".rendered.png and .difference.png";
  }
}

/// Pixels that are clearly red (the test objects), as a bounding box and centroid.
struct RedPixels {
  int count = 0, x0 = 1 << 20, y0 = 1 << 20, x1 = -1, y1 = -1;
  double cx = 0, cy = 0;
};
RedPixels redPixels(const Image& img) {
  RedPixels r;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      if (p[0] > 120 && p[0] > p[1] + 70 && p[0] > p[2] + 70) {
        ++r.count;
        r.cx += x + 0.5;
        r.cy += y + 0.5;
        r.x0 = std::min(r.x0, x);
        r.y0 = std::min(r.y0, y);
        r.x1 = std::max(r.x1, x);
        r.y1 = std::max(r.y1, y);
      }
    }
  if (r.count) r.cx /= r.count, r.cy /= r.count;
  return r;
}

/// Where a world point lands, in pixels from the top-left (pixel centres at +0.5).
Eigen::Vector2d project(const View& v, const Eigen::Vector3f& p) {
  const Eigen::Vector4f clip = v.projection * v.view * p.homogeneous();
  const Eigen::Vector2d ndc(clip.x() / clip.w(), clip.y() / clip.w());
  return {v.viewport.x + (ndc.x() * 0.5 + 0.5) * v.viewport.width,
          v.viewport.y + (0.5 - 0.5 * ndc.y()) * v.viewport.height};
}

RenderSettings plain() {
  RenderSettings s;
  s.ground = false;
  s.shadows = false;
  return s;
}

TEST(Renderer, ContextIsOpenGl45) {
  const std::string d = context().description();
  std::printf("%s\n", d.c_str());
  EXPECT_NE(d.find("4.5"), std::string::npos) << d;
}

TEST(Renderer, WorldPointLandsOnItsPixel) {
  Renderer r(context(), plain());
  const Eigen::Vector3f point(0.31f, -0.17f, 0.42f);
  const float half = 0.015f;
  r.setSceneMeshes(
      {{"marker", boxMesh(point - Eigen::Vector3f::Constant(half), point + Eigen::Vector3f::Constant(half)),
        Eigen::Vector3f(0.9f, 0.02f, 0.02f)}});
  const View v = cameraView({1.6f, -1.9f, 1.1f}, {0.0f, 0.1f, 0.2f});
  const Image img = renderOne(r, v);
  const RedPixels red = redPixels(img);
  ASSERT_GT(red.count, 10);
  const Eigen::Vector2d expected = project(v, point);
  EXPECT_NEAR(red.cx, expected.x(), 1.0);
  EXPECT_NEAR(red.cy, expected.y(), 1.0);
}

// A moving mesh (a kinematic body) lands where it is given, and moves when given again: a red capsule
// drawn at one point, then at another, is seen there and no longer at the first; the static meshes stay.
TEST(Renderer, MovingMeshesAreDrawnWhereTheyAreEachFrame) {
  Renderer r(context(), plain());
  const View v = cameraView({1.6f, -1.9f, 1.1f}, {0.0f, 0.1f, 0.2f});
  TriangleMesh capsule = capsuleMesh(0.04f, 0.1f);
  EXPECT_TRUE(topologyDefects(capsule).closedAndConsistent());
  EXPECT_GT(enclosedVolume(capsule), 0.0);
  for (const Eigen::Vector3f& at : {Eigen::Vector3f(0.3f, -0.2f, 0.4f), Eigen::Vector3f(-0.3f, 0.3f, 0.1f)}) {
    TriangleMesh moved = capsule;
    for (auto& p : moved.positions) p += at;
    r.setMovingMeshes({{"body", moved, Eigen::Vector3f(0.9f, 0.02f, 0.02f)}});
    const RedPixels red = redPixels(renderOne(r, v));
    ASSERT_GT(red.count, 10);
    const Eigen::Vector2d expected = project(v, at);
    EXPECT_NEAR(red.cx, expected.x(), 2.0);
    EXPECT_NEAR(red.cy, expected.y(), 2.0);
  }
  r.setMovingMeshes({});
  EXPECT_EQ(redPixels(renderOne(r, v)).count, 0);
}

// An off-axis frustum (as a CAVE wall gives) shows a wall-sized rectangle at the predicted pixels.
TEST(Renderer, OffAxisProjectionRendersTheExpectedSubRectangle) {
  Renderer r(context(), plain());
  // A thin red plate 2 m in front of the eye, seen through a frustum shifted right and up.
  const Eigen::Vector3f lo(-0.3f, 2.0f, -0.2f), hi(0.5f, 2.02f, 0.4f);
  r.setSceneMeshes({{"plate", boxMesh(lo, hi), Eigen::Vector3f(0.9f, 0.02f, 0.02f)}});
  View v;
  v.view = lookAt({0, 0, 0}, {0, 1, 0}, {0, 0, 1});
  v.projection = projectionFromTangents({-0.2f, 0.6f, -0.3f, 0.5f}, 0.1f, 10.0f);
  v.viewport = {0, 0, 200, 200};
  const Image img = r.renderFrame({v}, {{200, 200}}).front();
  const RedPixels red = redPixels(img);
  // The plate's near face spans x -0.3..0.5 and z -0.2..0.4 at 2 m: tangents -0.15..0.25, -0.1..0.2.
  const Eigen::Vector2d a = project(v, {lo.x(), lo.y(), hi.z()}), b = project(v, {hi.x(), lo.y(), lo.z()});
  EXPECT_NEAR(red.x0, a.x(), 1.0);
  EXPECT_NEAR(red.y0, a.y(), 1.0);
  EXPECT_NEAR(red.x1 + 1, b.x(), 1.0);
  EXPECT_NEAR(red.y1 + 1, b.y(), 1.0);
  // And the numbers from the tangents directly: x from (-0.15 + 0.2) / 0.8 * 200 = 12.5 px.
  EXPECT_NEAR(a.x(), 12.5, 1e-3);
  EXPECT_NEAR(a.y(), (0.5 - 0.2) / 0.8 * 200, 1e-3);
}

// Two views into two places of one target, and a second target: each view lands in its viewport.
TEST(Renderer, ViewsLandInTheirViewportsAndTargets) {
  Renderer r(context(), plain());
  r.setSceneMeshes({{"marker", boxMesh({-0.05f, -0.05f, -0.05f}, {0.05f, 0.05f, 0.05f}),
                     Eigen::Vector3f(0.9f, 0.02f, 0.02f)}});
  View left = cameraView({0, -1, 0}, {0, 0, 0}, 40, Eigen::Vector3f::UnitZ(), 100);
  View right = left;
  right.viewport = {100, 0, 100, 100};
  View other = left;
  other.target = 1;
  const auto images = r.renderFrame({left, right, other}, {{200, 100}, {100, 100}});
  ASSERT_EQ(images.size(), 2u);
  const RedPixels both = redPixels(images[0]);
  EXPECT_NEAR(both.cx, 100.0, 1.0);  // two markers, centred at 50 and 150
  EXPECT_LT(both.x0, 60);
  EXPECT_GT(both.x1, 140);
  EXPECT_NEAR(redPixels(images[1]).cx, 50.0, 1.0);
}

/// The lit box's scene: a box on the checkered floor, under the sun.
RenderSettings litBoxSettings() {
  RenderSettings s;
  s.checkerSize = 0.25f;
  return s;
}
std::vector<SceneMesh> litBox() {
  return {{"box", boxMesh({-0.3f, -0.3f, 0.0f}, {0.3f, 0.3f, 0.5f}), Eigen::Vector3f(0.75f, 0.35f, 0.2f)}};
}

TEST(Renderer, GoldenLitBox) {
  Renderer r(context(), litBoxSettings());
  r.setSceneMeshes(litBox());
  expectMatchesGolden(renderOne(r, cameraView({1.7f, -1.4f, 1.2f}, {0.0f, 0.0f, 0.2f})), "lit_box");
}

// The shadow map's size follows the views' pixel scale; a 512^2 map casts the lit box's shadow where the
// full-size map does (seen from the side it falls on), its edge a little softer.
TEST(Renderer, ShadowMapSizeFollowsThePixelScale) {
  EXPECT_EQ(shadowMapSizeFor(1.0), 2048);
  EXPECT_EQ(shadowMapSizeFor(0.6), 2048);
  EXPECT_EQ(shadowMapSizeFor(0.5), 1024);
  EXPECT_EQ(shadowMapSizeFor(0.25), 512);
  EXPECT_EQ(shadowMapSizeFor(0.02), 512);
  EXPECT_EQ(shadowMapSizeFor(3.0), 2048);
  auto render = [](int shadowMapSize, bool shadows) {
    RenderSettings s = litBoxSettings();
    s.shadowMapSize = shadowMapSize;
    s.shadows = shadows;
    Renderer r(context(), s);
    r.setSceneMeshes(litBox());
    return renderOne(r, cameraView({-1.6f, 1.5f, 1.3f}, {-0.2f, 0.2f, 0.1f}));  // on the shadow's side
  };
  const Image full = render(2048, true), small = render(512, true), none = render(2048, false);
  const ImageComparison shadow = compareImages(full, none, 6), scaled = compareImages(small, full, 6);
  std::printf(
      "lit box: the shadow changes %.2f %% of the pixels; a 512^2 map differs from 2048^2 in %.2f %%\n",
      100.0 * shadow.differingFraction, 100.0 * scaled.differingFraction);
  EXPECT_GT(shadow.differingFraction, 0.02);  // the box casts a shadow on the floor
  EXPECT_LT(scaled.differingFraction, 0.1 * shadow.differingFraction);
  EXPECT_GT(compareImages(small, full, 0).differing, 0) << "the shadow map's size was not used";
}

/// A slab of water 0.12 m deep over the checkered floor, seen obliquely.
TriangleMesh waterSlab() {
  return boxMesh({-0.6f, -0.6f, 0.0f}, {0.6f, 0.6f, 0.12f});
}
View waterCamera() {
  return cameraView({0.9f, -1.3f, 0.75f}, {0.0f, 0.0f, 0.0f}, 55.0f);
}

TEST(Renderer, GoldenWaterOverCheckeredFloor) {
  RenderSettings s;
  s.checkerSize = 0.1f;
  Renderer r(context(), s);
  r.setWater(waterSlab());
  expectMatchesGolden(renderOne(r, waterCamera()), "water_checker");
}

// The checker seen through the water is displaced by refraction and darkened by absorption: with both
// off, the water region shows the bare floor; with them on, it does not.
TEST(Renderer, WaterRefractsAndAbsorbs) {
  RenderSettings s;
  s.checkerSize = 0.1f;
  Renderer dry(context(), s);
  const Image floor = renderOne(dry, waterCamera());
  Renderer wet(context(), s);
  wet.setWater(waterSlab());
  const Image water = renderOne(wet, waterCamera());
  RenderSettings clear = s;
  clear.refractionStrength = 0.0f;
  Renderer straight(context(), clear);
  straight.setWater(waterSlab());
  const Image unrefracted = renderOne(straight, waterCamera());
  // The centre of the image looks through the water at the floor.
  int darker = 0, moved = 0, n = 0;
  for (int y = 110; y < 150; ++y)
    for (int x = 108; x < 148; ++x, ++n) {
      const std::uint8_t* f = floor.pixel(x, y);
      const std::uint8_t* w = water.pixel(x, y);
      const std::uint8_t* u = unrefracted.pixel(x, y);
      if (w[0] + 8 < f[0]) ++darker;                      // red is absorbed most
      if (std::abs(int{w[0]} - int{u[0]}) > 25) ++moved;  // checker edges shifted by refraction
    }
  EXPECT_GT(darker, n / 2) << "water does not absorb red";
  EXPECT_GT(moved, n / 50) << "refraction does not move the checker";
}

sim::Snapshot particleBall() {
  sim::Snapshot s;
  s.dimension = 3;
  s.l0 = 0.04;
  std::vector<float> pressure;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int k = 0; k <= 8; ++k) {
        const Eigen::Vector3f p(0.04f * i, 0.04f * j, 0.04f * k + 0.02f);
        if (std::hypot(p.x(), p.y()) > 0.26f) continue;
        s.positions.push_back(p);
        s.velocities.push_back(Eigen::Vector3f(0, 0, -0.1f * k));
        s.types.push_back(std::hypot(p.x(), p.y()) > 0.22f ? sim::ParticleType::Wall
                                                           : sim::ParticleType::Fluid);
        pressure.push_back(1000.0f * 9.81f * (0.34f - p.z()));
      }
  s.fields["pressure"] = pressure;
  return s;
}

TEST(Renderer, GoldenParticleView) {
  Renderer r(context(), RenderSettings{});
  ParticleColouring c;
  c.field = "pressure";
  r.setParticles(particleBall(), c);
  const auto [lo, hi] = r.particleRange();
  EXPECT_NEAR(lo, 1000 * 9.81 * (0.34 - 0.34), 1.0);
  EXPECT_NEAR(hi, 1000 * 9.81 * (0.34 - 0.02), 1.0);
  expectMatchesGolden(renderOne(r, cameraView({1.0f, -1.2f, 0.9f}, {0.0f, 0.0f, 0.15f}, 45.0f)),
                      "particles_pressure");
  ParticleColouring bad;
  bad.field = "vorticity";
  EXPECT_THROW(r.setParticles(particleBall(), bad), std::invalid_argument);
}

TEST(Renderer, SamePixelsEveryTime) {
  Renderer r(context(), RenderSettings{});
  r.setWater(waterSlab());
  const Image a = renderOne(r, waterCamera()), b = renderOne(r, waterCamera());
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(Renderer, MissingShaderFolderIsNamed) {
  try {
    Renderer r(context(), RenderSettings{}, "/nonexistent/shaders");
    FAIL() << "no error for a missing shader folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/shaders"), std::string::npos) << e.what();
  }
}

TEST(Image, PngRoundTripAndComparison) {
  Image a(5, 3);
  for (int i = 0; i < 15; ++i) a.rgba[4 * i] = static_cast<std::uint8_t>(17 * i), a.rgba[4 * i + 3] = 255;
  const std::string path = ::testing::TempDir() + "/mpscave_image.png";
  writePng(a, path);
  const Image b = readPng(path);
  EXPECT_EQ(b.width, 5);
  EXPECT_EQ(b.rgba, a.rgba);
  Image c = a;
  c.pixel(2, 1)[1] = 40;
  const ImageComparison cmp = compareImages(a, c, 10);
  EXPECT_EQ(cmp.differing, 1u);
  EXPECT_EQ(cmp.maxDifference, 40);
  EXPECT_THROW(readPng(path + ".missing"), std::runtime_error);
}

}  // namespace
}  // namespace mpscave::render
