#include "mpscave/render/Camera.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace mpscave::render {

Eigen::Matrix4f projectionFromTangents(const FrustumTangents& t, float near, float far) {
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = 2.0f / (t.right - t.left);
  p(0, 2) = (t.right + t.left) / (t.right - t.left);
  p(1, 1) = 2.0f / (t.up - t.down);
  p(1, 2) = (t.up + t.down) / (t.up - t.down);
  p(2, 2) = -(far + near) / (far - near);
  p(2, 3) = -2.0f * far * near / (far - near);
  p(3, 2) = -1.0f;
  return p;
}

FrustumTangents symmetricTangents(float fovY, float aspect) {
  const float up = std::tan(0.5f * fovY);
  return {-up * aspect, up * aspect, -up, up};
}

Eigen::Matrix4f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up) {
  const Eigen::Vector3f f = (target - eye).normalized();
  const Eigen::Vector3f s = f.cross(up).normalized();
  const Eigen::Vector3f u = s.cross(f);
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

}  // namespace mpscave::render
