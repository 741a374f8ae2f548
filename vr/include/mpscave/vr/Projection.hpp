#pragma once
// The one projection path: every view is an eye position, an orientation and four frustum tangents, in
// tracker space. CAVE walls get them from their corners and the tracked eye (Kooima, "Generalized
// perspective projection", 2008); HMD eyes from their pose and field of view (OpenXR's XrFovf). One
// function, render::projectionFromTangents, turns the tangents into the matrix.

#include <Eigen/Core>
#include <optional>

#include "mpscave/render/Camera.hpp"
#include "mpscave/render/View.hpp"
#include "mpscave/vr/Pose.hpp"

namespace mpscave::vr {

enum class Eye { Left, Right, Centre };
const char* eyeName(Eye eye);  ///< "left", "right", "centre"

/// An eye's view in tracker space.
struct EyeView {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();  ///< columns: the eye frame's right, up, back
  render::FrustumTangents tangents;
};

/// A field of view as OpenXR gives it: angles in radians from the view axis, left and down negative.
struct FovAngles {
  float left = -0.8f, right = 0.8f, up = 0.8f, down = -0.8f;
};

/// Where an eye of `head` sits: +-separation/2 along the head's own x axis (Centre: the head itself).
Eigen::Vector3f eyePosition(const Pose& head, Eye eye, float separation);

/// A rectangular screen by three corners in tracker space (lower-left, lower-right, upper-left).
struct ScreenCorners {
  Eigen::Vector3f lowerLeft, lowerRight, upperLeft;
  Eigen::Vector3f right() const { return (lowerRight - lowerLeft).normalized(); }
  Eigen::Vector3f up() const { return (upperLeft - lowerLeft).normalized(); }
  Eigen::Vector3f normal() const { return right().cross(up()).normalized(); }  ///< towards the viewer
  /// Signed distance of a point from the screen's plane, positive on the viewer's side.
  float distance(const Eigen::Vector3f& p) const { return normal().dot(p - lowerLeft); }
};

/// The view through a screen from `eye` (Kooima 2008): axes are the screen's, the tangents those of the
/// screen's edges seen from the eye. nullopt when the eye is less than `minDistance` in front of the
/// screen's plane (on it or behind it), where no frustum exists.
std::optional<EyeView> screenEyeView(const ScreenCorners& screen, const Eigen::Vector3f& eye,
                                     float minDistance = 1e-3f);

/// The view of an HMD eye at `eyePose` with field of view `fov`.
EyeView hmdEyeView(const Pose& eyePose, const FovAngles& fov);
render::FrustumTangents tangentsFromFov(const FovAngles& fov);

/// The renderer's view: eye-from-tracker composed with `trackerFromWorld` (the inverse navigation
/// transform), the projection from the tangents.
render::View renderView(const EyeView& view, const Eigen::Matrix4f& trackerFromWorld, float near, float far);

}  // namespace mpscave::vr
