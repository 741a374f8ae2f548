#pragma once
// The only thing the simulation hands on to other layers: an immutable copy of the particle state.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "mpscave/sim/Particles.hpp"

namespace mpscave::sim {

/// Particle state at one time, in particle-id order (id = index in the initial state, stable over a run).
/// 2D simulations store z = 0. Owned by value; safe to share between threads once built.
struct Snapshot {
  int dimension = 2;
  double time = 0.0;  ///< s
  std::int64_t step = 0;
  double l0 = 0.0;                          ///< m
  std::vector<Eigen::Vector3f> positions;   ///< m
  std::vector<Eigen::Vector3f> velocities;  ///< m/s
  std::vector<ParticleType> types;
  /// Named per-particle scalars: "pressure" (Pa), "number_density" (n/n0), "surface" (0/1).
  std::map<std::string, std::vector<float>> fields;
  /// The scene's bodies' centres at `time`, in their order (m; floating ones where the water has moved them).
  std::vector<Eigen::Vector3d> bodyCentres;

  std::size_t size() const { return positions.size(); }
};

}  // namespace mpscave::sim
