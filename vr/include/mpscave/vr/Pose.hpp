#pragma once
// Rigid poses in tracker space: metres, right-handed, y up, the CAVE's front wall ahead along -z (the
// same convention as OpenXR's stage space). A pose maps its local frame into its parent's.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mpscave::vr {

struct Pose {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();

  /// parent-from-local as a 4x4 matrix
  Eigen::Matrix4f matrix() const;
  Eigen::Vector3f apply(const Eigen::Vector3f& local) const { return position + orientation * local; }
  /// this * child: the child's pose expressed in this pose's parent
  Pose operator*(const Pose& child) const;
  Pose inverse() const;
};

/// The head of a person standing at the tracker origin (the CAVE floor's centre), eyes at 1.6 m,
/// looking at the front wall.
Pose defaultHeadPose();

/// Orientation from yaw (about +y: positive turns left), pitch (about +x: positive looks up) and roll
/// (about +z: positive tilts the head to the left), in degrees, applied as yaw * pitch * roll.
Eigen::Quaternionf yawPitchRoll(float yawDeg, float pitchDeg, float rollDeg);

/// Linear position, spherical orientation; t in [0, 1].
Pose interpolate(const Pose& a, const Pose& b, float t);

/// Pose from a rotation matrix (re-orthonormalised) and a position.
Pose poseFromRotation(const Eigen::Matrix3f& rotation, const Eigen::Vector3f& position);

}  // namespace mpscave::vr
