#include "mpscave/vr/Navigation.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace mpscave::vr {

namespace {

/// World-from-tracker rotation with heading 0: tracker y is the world's up, tracker -z its "ahead".
Eigen::Matrix3f baseRotation(WorldUp up) {
  Eigen::Matrix3f r = Eigen::Matrix3f::Identity();
  if (up == WorldUp::Z) r << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // x->x, y->z, z->-y
  return r;
}

Eigen::Vector3f upVector(WorldUp up) { return up == WorldUp::Z ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitY(); }

float deadZone(float v, float zone) {
  if (std::abs(v) < zone) return 0.0f;
  return std::copysign((std::abs(v) - zone) / (1.0f - zone), v);
}

}  // namespace

Navigation::Navigation(Eigen::Vector3f position, float heading, WorldUp up)
    : position_(std::move(position)), heading_(heading), up_(up) {}

Navigation Navigation::lookingAt(const Eigen::Vector3f& position, const Eigen::Vector3f& lookAt, WorldUp up) {
  // The direction in the world that tracker -z maps to at heading 0, and the angle to the target.
  const Eigen::Vector3f ahead = baseRotation(up) * Eigen::Vector3f(0, 0, -1);
  const Eigen::Vector3f u = upVector(up);
  Eigen::Vector3f d = lookAt - position;
  d -= d.dot(u) * u;
  if (d.norm() < 1e-6f) return Navigation(position, 0.0f, up);
  d.normalize();
  const float angle = std::atan2(ahead.cross(d).dot(u), ahead.dot(d));
  return Navigation(position, angle, up);
}

Eigen::Matrix4f Navigation::worldFromTracker() const {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<3, 3>(0, 0) = Eigen::AngleAxisf(heading_, upVector(up_)).toRotationMatrix() * baseRotation(up_);
  m.block<3, 1>(0, 3) = position_;
  return m;
}

Eigen::Matrix4f Navigation::trackerFromWorld() const {
  const Eigen::Matrix4f w = worldFromTracker();
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<3, 3>(0, 0) = w.block<3, 3>(0, 0).transpose();
  m.block<3, 1>(0, 3) = -(w.block<3, 3>(0, 0).transpose() * position_);
  return m;
}

Eigen::Vector3f Navigation::toWorld(const Eigen::Vector3f& p) const {
  const Eigen::Matrix4f w = worldFromTracker();
  return w.block<3, 3>(0, 0) * p + w.block<3, 1>(0, 3);
}

void Navigation::translateTracker(const Eigen::Vector3f& trackerDelta) {
  position_ += worldFromTracker().block<3, 3>(0, 0) * trackerDelta;
}

void Navigation::turnAbout(const Eigen::Vector3f& trackerPivot, float angle) {
  // Turning the tracker frame about a vertical axis through the pivot keeps the pivot where it is.
  const Eigen::Vector3f before = toWorld(trackerPivot);
  heading_ += angle;
  position_ += before - toWorld(trackerPivot);
}

void Navigation::fly(const WandState& wand, const Eigen::Vector3f& head, double dt, const NavigationSettings& s) {
  const float forward = deadZone(wand.joystick.y(), s.deadZone);
  const float turn = -deadZone(wand.joystick.x(), s.deadZone);  // pushing right turns right
  Eigen::Vector3f pointing = wand.pose.orientation * Eigen::Vector3f(0, 0, -1);
  pointing.y() = 0.0f;
  if (pointing.norm() > 1e-3f) translateTracker(pointing.normalized() * forward * s.speed * static_cast<float>(dt));
  turnAbout(Eigen::Vector3f(head.x(), 0.0f, head.z()), turn * s.turnRate * 3.14159265f / 180.0f * static_cast<float>(dt));
}

void Navigation::move(float forward, float right, float turn, double dt, const NavigationSettings& s) {
  translateTracker(Eigen::Vector3f(right, 0.0f, -forward) * s.speed * static_cast<float>(dt));
  turnAbout(Eigen::Vector3f::Zero(), turn * s.turnRate * 3.14159265f / 180.0f * static_cast<float>(dt));
}

}  // namespace mpscave::vr
