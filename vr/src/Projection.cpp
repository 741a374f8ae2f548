#include "mpscave/vr/Projection.hpp"

#include <cmath>

namespace mpscave::vr {

const char* eyeName(Eye eye) {
  switch (eye) {
    case Eye::Left:
      return "left";
    case Eye::Right:
      return "right";
    case Eye::Centre:
      return "centre";
  }
  return "?";
}

Eigen::Vector3f eyePosition(const Pose& head, Eye eye, float separation) {
  const float side = eye == Eye::Left ? -0.5f : eye == Eye::Right ? 0.5f : 0.0f;
  return head.apply(Eigen::Vector3f(side * separation, 0.0f, 0.0f));
}

std::optional<EyeView> screenEyeView(const ScreenCorners& s, const Eigen::Vector3f& eye, float minDistance) {
  const Eigen::Vector3f vr = s.right(), vu = s.up(), vn = s.normal();
  const Eigen::Vector3f va = s.lowerLeft - eye, vb = s.lowerRight - eye, vc = s.upperLeft - eye;
  const float d = -va.dot(vn);  // the eye's distance from the screen's plane
  if (!(d >= minDistance)) return std::nullopt;
  EyeView v;
  v.position = eye;
  v.axes.col(0) = vr;
  v.axes.col(1) = vu;
  v.axes.col(2) = vn;
  v.tangents = {vr.dot(va) / d, vr.dot(vb) / d, vu.dot(va) / d, vu.dot(vc) / d};
  return v;
}

render::FrustumTangents tangentsFromFov(const FovAngles& fov) {
  return {std::tan(fov.left), std::tan(fov.right), std::tan(fov.down), std::tan(fov.up)};
}

EyeView hmdEyeView(const Pose& eyePose, const FovAngles& fov) {
  EyeView v;
  v.position = eyePose.position;
  v.axes = eyePose.orientation.toRotationMatrix();
  v.tangents = tangentsFromFov(fov);
  return v;
}

render::View renderView(const EyeView& v, const Eigen::Matrix4f& trackerFromWorld, float near, float far) {
  Eigen::Matrix4f eyeFromTracker = Eigen::Matrix4f::Identity();
  eyeFromTracker.block<3, 3>(0, 0) = v.axes.transpose();
  eyeFromTracker.block<3, 1>(0, 3) = -(v.axes.transpose() * v.position);
  render::View out;
  out.view = eyeFromTracker * trackerFromWorld;
  out.projection = render::projectionFromTangents(v.tangents, near, far);
  return out;
}

}  // namespace mpscave::vr
