// The one projection path against hand-computed cases, OpenXR's projection-from-fov formula, seams
// between walls and the sign of stereo disparity.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "VrTestSupport.hpp"
#include "mpscave/vr/Display.hpp"
#include "mpscave/vr/Projection.hpp"

namespace mpscave::vr {
namespace {

using test::ndc;

const Eigen::Matrix4f kIdentity = Eigen::Matrix4f::Identity();

ScreenCorners frontWall() { return {{-1.5f, 0, -1.5f}, {1.5f, 0, -1.5f}, {-1.5f, 3, -1.5f}}; }
ScreenCorners leftWall() { return {{-1.5f, 0, 1.5f}, {-1.5f, 0, -1.5f}, {-1.5f, 3, 1.5f}}; }

void expectTangents(const render::FrustumTangents& t, float l, float r, float d, float u) {
  EXPECT_NEAR(t.left, l, 1e-5f);
  EXPECT_NEAR(t.right, r, 1e-5f);
  EXPECT_NEAR(t.down, d, 1e-5f);
  EXPECT_NEAR(t.up, u, 1e-5f);
}

TEST(Projection, CentredEyeGivesASymmetricFrustum) {
  const auto v = screenEyeView(frontWall(), {0.0f, 1.5f, 0.0f});
  ASSERT_TRUE(v);
  expectTangents(v->tangents, -1, 1, -1, 1);
  // ... which is the ordinary 90-degree perspective looking down -z.
  const render::View rv = renderView(*v, kIdentity, 0.1f, 100.0f);
  const Eigen::Matrix4f symmetric = render::projectionFromTangents(render::symmetricTangents(3.14159265f / 2, 1.0f), 0.1f, 100.0f);
  EXPECT_TRUE(rv.projection.isApprox(symmetric, 1e-5f));
  EXPECT_FLOAT_EQ(rv.projection(0, 2), 0.0f);
  EXPECT_FLOAT_EQ(rv.projection(1, 2), 0.0f);
  EXPECT_TRUE((rv.view.block<3, 3>(0, 0).isIdentity(1e-6f)));
}

TEST(Projection, OffCentreEyeGivesTheHandComputedTangents) {
  const Eigen::Vector3f eye(0.5f, 1.2f, 0.3f);
  // Front wall: 1.8 m away; edges at x = -1.5, 1.5 and y = 0, 3.
  const auto f = screenEyeView(frontWall(), eye);
  ASSERT_TRUE(f);
  expectTangents(f->tangents, -2.0f / 1.8f, 1.0f / 1.8f, -1.2f / 1.8f, 1.8f / 1.8f);
  // Left wall (plane x = -1.5, its right towards -z): 2 m away; its left edge at z = 1.5, right at -1.5.
  const auto l = screenEyeView(leftWall(), eye);
  ASSERT_TRUE(l);
  expectTangents(l->tangents, -1.2f / 2.0f, 1.8f / 2.0f, -1.2f / 2.0f, 1.8f / 2.0f);
  EXPECT_TRUE(l->axes.col(2).isApprox(Eigen::Vector3f::UnitX()));
  // The wall's corners land on the corners of clip space.
  const render::View rv = renderView(*f, kIdentity, 0.05f, 50.0f);
  const Eigen::Vector3f ll = ndc(rv, frontWall().lowerLeft), ul = ndc(rv, frontWall().upperLeft);
  EXPECT_NEAR(ll.x(), -1.0f, 1e-5f);
  EXPECT_NEAR(ll.y(), -1.0f, 1e-5f);
  EXPECT_NEAR(ul.y(), 1.0f, 1e-5f);
}

TEST(Projection, EyeOnOrBehindTheWallHasNoFrustum) {
  EXPECT_FALSE(screenEyeView(frontWall(), {0.0f, 1.5f, -1.5f}));  // on the plane
  EXPECT_FALSE(screenEyeView(frontWall(), {0.0f, 1.5f, -1.6f}));  // behind it
  EXPECT_TRUE(screenEyeView(frontWall(), {0.0f, 1.5f, -1.49f}));
}

/// OpenXR's projection from an XrFovf for OpenGL clip space (the formula of the OpenXR SDK's
/// xr_linear.h, CreateProjectionFov with GRAPHICS_OPENGL), written out here from the formula.
Eigen::Matrix4f openXrProjection(const FovAngles& fov, float nearZ, float farZ) {
  const float tanLeft = std::tan(fov.left), tanRight = std::tan(fov.right);
  const float tanDown = std::tan(fov.down), tanUp = std::tan(fov.up);
  const float width = tanRight - tanLeft, height = tanUp - tanDown, offsetZ = nearZ;
  float m[16];  // column-major
  m[0] = 2.0f / width;
  m[4] = 0.0f;
  m[8] = (tanRight + tanLeft) / width;
  m[12] = 0.0f;
  m[1] = 0.0f;
  m[5] = 2.0f / height;
  m[9] = (tanUp + tanDown) / height;
  m[13] = 0.0f;
  m[2] = 0.0f;
  m[6] = 0.0f;
  m[10] = -(farZ + offsetZ) / (farZ - nearZ);
  m[14] = -(farZ * (nearZ + offsetZ)) / (farZ - nearZ);
  m[3] = 0.0f;
  m[7] = 0.0f;
  m[11] = -1.0f;
  m[15] = 0.0f;
  return Eigen::Map<Eigen::Matrix4f>(m);
}

TEST(Projection, HmdPathEqualsOpenXrsProjectionFromFov) {
  constexpr float deg = 3.14159265f / 180.0f;
  const FovAngles fov{-50 * deg, 43 * deg, 45 * deg, -52 * deg};
  Pose eye;
  eye.position = {0.1f, 1.7f, -0.2f};
  eye.orientation = yawPitchRoll(30, -10, 5);
  const render::View v = renderView(hmdEyeView(eye, fov), kIdentity, 0.05f, 500.0f);
  EXPECT_TRUE(v.projection.isApprox(openXrProjection(fov, 0.05f, 500.0f), 1e-6f));
  // The view matrix is the inverse of the eye's pose, as OpenXR's views are.
  EXPECT_TRUE((v.view * eye.matrix()).isIdentity(1e-5f));
}

TEST(Projection, EyesSitAlongTheHeadsOwnXAxis) {
  Pose head;
  head.position = {0.2f, 1.6f, 0.1f};
  head.orientation = yawPitchRoll(40, 0, 20);
  const Eigen::Vector3f l = eyePosition(head, Eye::Left, 0.064f), r = eyePosition(head, Eye::Right, 0.064f);
  EXPECT_NEAR((r - l).norm(), 0.064f, 1e-6f);
  EXPECT_TRUE((r - l).normalized().isApprox(head.orientation * Eigen::Vector3f::UnitX(), 1e-5f));
  EXPECT_TRUE((0.5f * (l + r)).isApprox(head.position, 1e-6f));
}

TEST(Projection, APointOnTheSharedEdgeProjectsToTheSameEdgeOnBothWalls) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3f eye(1.2f * u(rng), 1.5f + 0.5f * u(rng), 1.2f * u(rng));
    const render::View f = renderView(*screenEyeView(frontWall(), eye), kIdentity, 0.05f, 50.0f);
    const render::View l = renderView(*screenEyeView(leftWall(), eye), kIdentity, 0.05f, 50.0f);
    const Eigen::Vector3f p(-1.5f, 1.5f + 1.4f * u(rng), -1.5f);  // on the front-left edge
    const Eigen::Vector3f a = ndc(f, p), b = ndc(l, p);
    EXPECT_NEAR(a.x(), -1.0f, 1e-4f);  // the front wall's left edge
    EXPECT_NEAR(b.x(), 1.0f, 1e-4f);   // the left wall's right edge
    EXPECT_NEAR(a.y(), b.y(), 1e-4f);  // at the same height
  }
}

TEST(Projection, AStraightLineAcrossTwoWallsMeetsAtTheEdge) {
  // A line in the room crossing from the front wall's view into the left wall's; on each wall its image
  // is straight, and the two images extended to the shared edge meet there.
  const Eigen::Vector3f eye(0.4f, 1.6f, 0.5f);
  const render::View f = renderView(*screenEyeView(frontWall(), eye), kIdentity, 0.05f, 50.0f);
  const render::View l = renderView(*screenEyeView(leftWall(), eye), kIdentity, 0.05f, 50.0f);
  const Eigen::Vector3f a(0.5f, 2.2f, -3.0f), b(-3.5f, 0.8f, -0.5f);
  std::vector<Eigen::Vector2f> onFront, onLeft;
  for (int i = 0; i <= 200; ++i) {
    const Eigen::Vector3f p = a + (b - a) * (i / 200.0f);
    const Eigen::Vector3f nf = ndc(f, p), nl = ndc(l, p);
    if (std::abs(nf.x()) <= 1 && std::abs(nf.y()) <= 1 && (p - eye).dot(Eigen::Vector3f(0, 0, -1)) > 0) onFront.push_back(nf.head<2>());
    if (std::abs(nl.x()) <= 1 && std::abs(nl.y()) <= 1 && (p - eye).dot(Eigen::Vector3f(-1, 0, 0)) > 0) onLeft.push_back(nl.head<2>());
  }
  ASSERT_GT(onFront.size(), 10u);
  ASSERT_GT(onLeft.size(), 10u);
  auto fit = [](const std::vector<Eigen::Vector2f>& pts, float& slope, float& offset) {
    const Eigen::Vector2f p0 = pts.front(), p1 = pts.back();
    slope = (p1.y() - p0.y()) / (p1.x() - p0.x());
    offset = p0.y() - slope * p0.x();
    float worst = 0.0f;
    for (const auto& p : pts) worst = std::max(worst, std::abs(p.y() - (slope * p.x() + offset)));
    return worst;
  };
  float sf, of, sl, ol;
  EXPECT_LT(fit(onFront, sf, of), 1e-4f);
  EXPECT_LT(fit(onLeft, sl, ol), 1e-4f);
  EXPECT_NEAR(sf * -1.0f + of, sl * 1.0f + ol, 1e-4f);  // front's left edge meets left's right edge
}

TEST(Projection, DisparityHasTheRightSignAndSwapEyesSwapsIt) {
  Display d = loadDisplay(test::asset("cave4.json"));
  const Pose head = defaultHeadPose();  // 1.5 m from the front wall
  auto disparity = [&](const Eigen::Vector3f& p) {
    const DisplayViews views = displayViews(d, head);
    float xl = 0, xr = 0;
    for (const auto& v : views.views) {
      if (d.screens[static_cast<std::size_t>(v.screen)].name != "front") continue;
      const float x = ndc(renderView(v.view, kIdentity, 0.05f, 50.0f), p).x();
      (v.eye == Eye::Left ? xl : xr) = x;
    }
    return xl - xr;  // > 0: crossed (in front of the screen), < 0: uncrossed (behind it)
  };
  const Eigen::Vector3f inFront(0.0f, 1.6f, -0.75f), behind(0.0f, 1.6f, -3.0f), onWall(0.3f, 1.6f, -1.5f);
  // Left eye at x = -0.032: the point in front of the wall appears at +0.032 m on the wall (NDC /1.5).
  EXPECT_NEAR(disparity(inFront), 2 * 0.064f / 3.0f, 1e-4f);
  EXPECT_LT(disparity(behind), 0.0f);
  EXPECT_NEAR(disparity(onWall), 0.0f, 1e-5f);
  d.swapEyes = true;
  EXPECT_NEAR(disparity(inFront), -2 * 0.064f / 3.0f, 1e-4f);
  EXPECT_GT(disparity(behind), 0.0f);
}

TEST(Projection, AnEyeBehindAWallSkipsThatWallOnly) {
  const Display d = loadDisplay(test::asset("cave4.json"));
  Pose head = defaultHeadPose();
  head.position = {-1.6f, 1.6f, 0.0f};  // stepped out through the left wall
  const DisplayViews v = displayViews(d, head);
  ASSERT_EQ(v.skipped.size(), 2u);  // both eyes of the left wall
  for (const auto& s : v.skipped) {
    EXPECT_EQ(d.screens[static_cast<std::size_t>(s.screen)].name, "left");
    EXPECT_LT(s.distance, 0.0f);
  }
  EXPECT_EQ(v.views.size(), 6u);
}

}  // namespace
}  // namespace mpscave::vr
