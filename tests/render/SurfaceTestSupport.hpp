#pragma once
// Particle sets and mesh measurements for the surface tests.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <utility>

#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::render::test {

inline sim::Snapshot emptySnapshot(int dimension, double l0) {
  sim::Snapshot s;
  s.dimension = dimension;
  s.l0 = l0;
  return s;
}

inline void addParticle(sim::Snapshot& s, const Eigen::Vector3f& p,
                        sim::ParticleType type = sim::ParticleType::Fluid) {
  s.positions.push_back(p);
  s.velocities.push_back(Eigen::Vector3f::Zero());
  s.types.push_back(type);
}

/// Lattice points (spacing l0) inside a ball of `radius` around `centre`, with optional jitter.
inline sim::Snapshot latticeBall(double l0, double radius, const Eigen::Vector3d& centre,
                                 double jitter = 0.0) {
  sim::Snapshot s = emptySnapshot(3, l0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const int n = static_cast<int>(std::ceil(radius / l0)) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Eigen::Vector3d q = l0 * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        if (q.norm() > radius) continue;
        const Eigen::Vector3d p = centre + q + l0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        addParticle(s, p.cast<float>());
      }
  return s;
}

inline Eigen::Vector3d faceNormal(const TriangleMesh& m, std::size_t t) {
  const Eigen::Vector3d a = m.positions[m.indices[3 * t]].cast<double>();
  const Eigen::Vector3d b = m.positions[m.indices[3 * t + 1]].cast<double>();
  const Eigen::Vector3d c = m.positions[m.indices[3 * t + 2]].cast<double>();
  return (b - a).cross(c - a);
}

}  // namespace mpscave::render::test
