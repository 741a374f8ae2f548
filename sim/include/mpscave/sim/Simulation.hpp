#pragma once
// The MPS simulation (docs/method.md): process 1 (eq. 16-17), process 2 with the selected pressure
// source, free surface, walls, collision, adaptive time step and failure detection.

#include <array>
#include <cstdint>
#include <functional>
#include <vector>
#include <limits>
#include <memory>
#include <string>

#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::sim {

/// What one step did.
struct StepReport {
  std::int64_t step = 0;
  double time = 0.0;  ///< s, after the step
  double dt = 0.0;    ///< s, the step used
  int solverIterations = 0;
  double solverResidual = 0.0;
  std::size_t unknowns = 0;           ///< rows of the pressure system
  std::size_t surfaceParticles = 0;   ///< Dirichlet (P = 0) particles
  std::size_t isolatedParticles = 0;  ///< in clusters without a Dirichlet particle: set to P = 0, not solved
  bool neighbourListRebuilt = false;  ///< particles moved further than the list's skin and it was rebuilt
  std::size_t relisted = 0;           ///< particles whose lists were made again after the collisions
  std::size_t emitted = 0;            ///< fluid particles added by inflows before this step
  std::size_t removed = 0;            ///< fluid particles removed by outflows before this step
};

/// A solid given by its signed distance (m, negative inside), for the scene's meshes: the simulation
/// samples it on the particle lattice within `bounds` (which must hold the solid and l0/2 around it).
struct SolidShape {
  std::string name;
  Box bounds;
  std::function<double(const Eigen::Vector3d&)> distance;
  int wallLayers = 2;
  int dummyLayers = 1;
};

/// Whole-state figures for the diagnostics file.
/// A kinematic body's state (Scene::bodies).
struct BodyState {
  std::string name;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();    ///< m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s
  /// The force the water put on it over the last step (pressure and viscosity through the distance walls'
  /// terms), N (N per metre of depth in 2D).
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
};

struct Diagnostics {
  double time = 0.0;
  std::size_t fluidParticles = 0;
  double volume =
      0.0;  ///< sum over fluid of l0^d n0 / max(n_i, n0), m^3 (m^2 in 2D): shrinks under compression
  double kineticEnergy = 0.0;  ///< J (J/m in 2D), with particle mass rho0 l0^d
  double frontX = 0.0;         ///< largest x of a fluid particle centre, m (the surge front)
  double maxSpeed = 0.0;       ///< m/s
  std::vector<BodyState> bodies;
};

/// Accumulated wall time per phase, seconds.
struct PhaseTimes {
  enum Phase { Neighbours, NumberDensity, Viscosity, Assembly, Solve, Correction, Count };
  std::array<double, Count> seconds{};
  double solveSetupSeconds = 0.0;  ///< part of Solve: the solver's setup (preconditioner, deflation, factor)
  static const char* name(int phase);
};

class Simulation {
 public:
  /// Builds the particles of a validated scene. Dimension 2 or 3. `solids` are the shapes of the scene's
  /// meshes, one per mesh in order (app::sceneSolids builds them); std::invalid_argument if they are missing.
  static std::unique_ptr<Simulation> create(const Scene& scene, const std::vector<SolidShape>& solids = {});
  virtual ~Simulation() = default;

  /// Advances one step of the scene's size, shortened (evenly over the steps left) so that the time
  /// `limit` seconds ahead is landed on exactly. Throws SimulationFailure (the state is then not to be used).
  virtual StepReport step(double limit = std::numeric_limits<double>::infinity()) = 0;

  virtual double time() const = 0;
  virtual std::int64_t stepCount() const = 0;
  virtual std::size_t particleCount(ParticleType type) const = 0;
  virtual Snapshot snapshot() const = 0;
  /// The fluid particles alone, positions and velocities in id order (the fluid of snapshot(), in the same
  /// order), no fields: what a water surface needs (snapshot() also gathers every particle's fields and
  /// the mirrored walls' pressure: 1 ms of the knee-deep room's 1.3, 30 times a simulated second live).
  virtual Snapshot fluidSnapshot() const = 0;
  virtual Diagnostics diagnostics() const = 0;
  virtual const PhaseTimes& phaseTimes() const = 0;
  virtual const Scene& scene() const = 0;
};

}  // namespace mpscave::sim
