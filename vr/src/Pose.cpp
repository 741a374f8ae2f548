#include "mpscave/vr/Pose.hpp"

#include <cmath>

namespace mpscave::vr {

namespace {
constexpr float kDegree = 3.14159265358979f / 180.0f;
}

Eigen::Matrix4f Pose::matrix() const {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<3, 3>(0, 0) = orientation.toRotationMatrix();
  m.block<3, 1>(0, 3) = position;
  return m;
}

Pose Pose::operator*(const Pose& child) const {
  return {apply(child.position), (orientation * child.orientation).normalized()};
}

Pose Pose::inverse() const {
  const Eigen::Quaternionf q = orientation.conjugate();
  return {-(q * position), q};
}

Pose defaultHeadPose() {
  return {Eigen::Vector3f(0.0f, 1.6f, 0.0f), Eigen::Quaternionf::Identity()};
}

Eigen::Quaternionf yawPitchRoll(float yawDeg, float pitchDeg, float rollDeg) {
  return Eigen::Quaternionf(Eigen::AngleAxisf(yawDeg * kDegree, Eigen::Vector3f::UnitY()) *
                            Eigen::AngleAxisf(pitchDeg * kDegree, Eigen::Vector3f::UnitX()) *
                            Eigen::AngleAxisf(rollDeg * kDegree, Eigen::Vector3f::UnitZ()));
}

Pose interpolate(const Pose& a, const Pose& b, float t) {
  return {a.position + t * (b.position - a.position), a.orientation.slerp(t, b.orientation).normalized()};
}

Pose poseFromRotation(const Eigen::Matrix3f& rotation, const Eigen::Vector3f& position) {
  return {position, Eigen::Quaternionf(rotation).normalized()};
}

}  // namespace mpscave::vr
