#pragma once
// View and projection matrices (OpenGL conventions: right-handed eye space looking down -z, clip depth
// -1..1). The one function that turns frustum tangents into a projection lives here; CAVE walls and HMD
// eyes (vr/) both reach it.

#include <Eigen/Core>

namespace mpscave::render {

/// Tangents of the frustum's half-angles at unit distance from the eye: left and down are normally
/// negative (OpenXR's XrFovf angles give tan(angleLeft), tan(angleRight), tan(angleDown), tan(angleUp)).
struct FrustumTangents {
  float left = -1.0f, right = 1.0f, down = -1.0f, up = 1.0f;
};

/// The projection of the one projection path: an off-axis perspective from the tangents.
Eigen::Matrix4f projectionFromTangents(const FrustumTangents& t, float near, float far);

/// Symmetric frustum of vertical field of view `fovY` (radians) and aspect width / height.
FrustumTangents symmetricTangents(float fovY, float aspect);

/// World-to-eye matrix of an eye at `eye` looking at `target` with `up` roughly up.
Eigen::Matrix4f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up);

}  // namespace mpscave::render
