// The time step, process 1 (viscosity and gravity, eq. 16-17 in docs/method.md) and the collisions
// (MpsSimulation.hpp).

#include <algorithm>
#include <cmath>

#include "MpsSimulation.hpp"

namespace mpscave::sim {
namespace detail {

template <int Dim>
double MpsSimulation<Dim>::chooseTimeStep() const {
  if (scene_.stepMode == TimeStepMode::Fixed) return scene_.fixedDt;
  const double vmax = std::sqrt(parallelMax(
      x_.size(), [&](std::size_t i) { return type_[i] == ParticleType::Fluid ? v_[i].squaredNorm() : 0.0; }));
  double dt = scene_.maxDt;
  // A moving body meets the water at the sum of their speeds.
  const double meeting = vmax + boundary_->fastestSolid();
  if (meeting > 0) dt = std::min(dt, scene_.courant * l0_ / meeting);
  if (scene_.nu > 0) dt = std::min(dt, scene_.viscousNumber * l0_ * l0_ / scene_.nu);
  // A particle at rest must not fall more than a Courant fraction of l0 in one step under gravity.
  const double g = gravity_.norm();
  if (g > 0) dt = std::min(dt, std::sqrt(2.0 * scene_.courant * l0_ / g));
  return dt;
}

template <int Dim>
void MpsSimulation<Dim>::predict(double dt, bool sameParticles) {
  // Process 1, eq. 16-17: viscosity and gravity, explicit.
  PhaseTimer timer(times_, PhaseTimes::Viscosity);
  const std::size_t n = x_.size();
  xStar_.resize(n);
  vStar_.resize(n);
  const double nu = scene_.nu;
  parallelFor(n, [&](std::size_t i) {
    if (type_[i] != ParticleType::Fluid) {
      xStar_[i] = x_[i];
      vStar_[i] = v_[i];
      return;
    }
    if (driven_[i]) {  // inside an inflow zone: moved at the inflow's velocity
      vStar_[i] = drivenVelocity(i);
      xStar_[i] = x_[i] + dt * vStar_[i];
      return;
    }
    Vec acc = gravity_;
    if (nu > 0) {
      acc += nu * Ops::template laplacian<Vec>(i, type_, x_, v_, neighbours(i), reLap_, k_.n0Laplacian,
                                               k_.lambda, kPressureTypes);
      // A distance wall's virtual particles at U[n] (Boundary.hpp: no-slip or free-slip).
      if (boundary_->hasTerms()) {
        WallTerms<Dim> fresh;
        const WallTerms<Dim>* wall = nullptr;
        if (sameParticles && wallNear_.size() == n) {
          if (wallNear_[i]) wall = &wallTerms_[i];
        } else if ((fresh = boundary_->termsAt(x_[i])).near) {
          wall = &fresh;
        }
        if (wall) {
          acc += nu * (2.0 * Dim / (k_.lambda * k_.n0Laplacian)) * wall->laplacianWeight *
                 boundary_->velocityDifference(v_[i], *wall);
          if (wall->moving)
            acc += nu * (2.0 * Dim / (k_.lambda * k_.n0Laplacian)) * boundary_->movingViscousSum(*wall);
        }
      }
    }
    vStar_[i] = v_[i] + dt * acc;
    xStar_[i] = x_[i] + dt * vStar_[i];
  });
}

template <int Dim>
void MpsSimulation<Dim>::collide(double dt) {
  // Approaching relative velocity below the collision distance is removed with restitution e; solids
  // do not move. Velocity changes come from the pass's starting state (order independent). A pass after
  // the first looks again at the pairs with a particle that the previous pass changed: the sum of a
  // particle's pushes can drive it into a third particle (in thin sheets on the floor at Courant 0.4,
  // two particles 0.27 l0 apart took 45 kPa and left at 50 m/s).
  PhaseTimer timer(times_, PhaseTimes::Viscosity);
  const double dc2 = std::pow(scene_.collisionDistance * l0_, 2);
  const double e = scene_.restitution;
  const std::size_t n = x_.size();
  const bool walls = boundary_->hasTerms();
  dv_.assign(n, Vec::Zero());
  passDv_.resize(n);
  changed_.assign(n, 1);  // the first pass looks at every pair
  for (int pass = 0; pass < scene_.collisionPasses; ++pass) {
    // A pair moves at most dt (|V*_i| + fastest) relative to each other in the step.
    const double fastest = std::sqrt(parallelMax(n, [&](std::size_t i) { return vStar_[i].squaredNorm(); }));
    parallelFor(n, [&](std::size_t i) {
      passDv_[i] = Vec::Zero();
      if (type_[i] != ParticleType::Fluid || driven_[i] || (pass > 0 && !affected_[i])) return;
      const double reach2 = dc2 + std::pow(dt * (vStar_[i].norm() + fastest), 2);
      Vec dv = Vec::Zero();
      for (std::uint32_t j : neighbours(i)) {
        if (!changed_[i] && !changed_[j]) continue;  // as the previous pass left it: no collision
        dv += collisionOf(i, j, xStar_[j] - xStar_[i], dt, dc2, reach2, e);
      }
      // Distance walls, in the first pass: the collision with the solids' surface (Boundary.hpp).
      if (pass == 0 && walls) dv += boundary_->collision(xStar_[i], Vec(vStar_[i] + dv), e);
      passDv_[i] = dv;
    });
    parallelFor(n, [&](std::size_t i) {
      changed_[i] = !passDv_[i].isZero();
      if (!changed_[i]) return;
      vStar_[i] += passDv_[i];
      xStar_[i] += dt * passDv_[i];
      dv_[i] += passDv_[i];
    });
    if (pass + 1 == scene_.collisionPasses) break;
    // The next pass looks at the changed particles and their neighbours (a fluid pair is in both lists).
    affected_.assign(n, 0);
    bool any = false;
    for (std::size_t i = 0; i < n; ++i)
      if (changed_[i]) {
        any = true;
        affected_[i] = 1;
        for (std::uint32_t j : neighbours(i)) affected_[j] = 1;
      }
    if (!any) break;
  }
}

// The members defined here, for both dimensions.
template double MpsSimulation<2>::chooseTimeStep() const;
template double MpsSimulation<3>::chooseTimeStep() const;
template void MpsSimulation<2>::predict(double dt, bool sameParticles);
template void MpsSimulation<3>::predict(double dt, bool sameParticles);
template void MpsSimulation<2>::collide(double dt);
template void MpsSimulation<3>::collide(double dt);

}  // namespace detail

}  // namespace mpscave::sim
