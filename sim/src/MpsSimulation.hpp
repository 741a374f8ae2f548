#pragma once
// The MPS simulation (docs/method.md), one code base for Dim = 2 and Dim = 3: its state and the phases of
// a step, private to sim/. Its members are defined by concern:
//   MpsSimulation.cpp   construction, the order of a step's phases, snapshots, diagnostics, the checks;
//   ParticleSetup.cpp   the particles a scene starts with, inflows and outflows;
//   NeighbourPairs.cpp  the sort into cell order, neighbour lists and pairs, relisting after collisions;
//   Prediction.cpp      the time step, process 1 (viscosity, gravity) and the collisions;
//   PressureStep.cpp    source and free surface, the pressure system and its solve, the correction.
// The solids act through a boundary model (Boundary.hpp): particle walls, whose particles are in this
// class's arrays, or distance walls.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Dense>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/NeighbourGrid.hpp"
#include "mpscave/sim/PressureSolver.hpp"
#include "mpscave/sim/Simulation.hpp"

#include "Boundary.hpp"
#include "CellCorners.hpp"
#include "Parallel.hpp"
#include "SolidBoxes.hpp"
#include "SolidField.hpp"

namespace mpscave::sim::detail {

using Clock = std::chrono::steady_clock;

/// Runs f(i) for i in [0, n) in parallel (TBB), in place on one thread (Parallel.hpp).
template <class F>
void parallelFor(std::size_t n, F&& f, std::size_t grain = 256) {
  if (oneThread()) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
                    });
}

/// Largest value of f(i) over [0, n), in parallel.
template <class F>
double parallelMax(std::size_t n, F&& f) {
  if (oneThread()) {
    double m = 0.0;
    for (std::size_t i = 0; i < n; ++i) m = std::max(m, f(i));
    return m;
  }
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 1024), 0.0,
      [&](const tbb::blocked_range<std::size_t>& r, double m) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) m = std::max(m, f(i));
        return m;
      },
      [](double a, double b) { return std::max(a, b); });
}

/// The smallest i in [0, n) with f(i) true, or n: chunks searched in parallel, each from its start.
template <class F>
std::size_t firstWhere(std::size_t n, F&& f) {
  if (oneThread()) {
    for (std::size_t i = 0; i < n; ++i)
      if (f(i)) return i;
    return n;
  }
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 4096), n,
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t first) {
        for (std::size_t i = r.begin(); i != r.end() && i < first; ++i)
          if (f(i)) return i;
        return first;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
}

class PhaseTimer {
 public:
  PhaseTimer(PhaseTimes& t, int phase) : t_(t), phase_(phase), start_(Clock::now()) {}
  ~PhaseTimer() { t_.seconds[phase_] += std::chrono::duration<double>(Clock::now() - start_).count(); }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  PhaseTimes& t_;
  int phase_;
  Clock::time_point start_;
};

template <int Dim>
class MpsSimulation final : public Simulation {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  using Ops = Operators<Dim>;

  MpsSimulation(const Scene& scene, const std::vector<SolidShape>& solids);

  StepReport step(double limit) override;
  double time() const override { return time_; }
  std::int64_t stepCount() const override { return step_; }
  std::size_t particleCount(ParticleType t) const override { return counts_[static_cast<int>(t)]; }
  Snapshot snapshot() const override;
  Snapshot fluidSnapshot() const override;
  Diagnostics diagnostics() const override;
  const PhaseTimes& phaseTimes() const override { return times_; }
  const Scene& scene() const override { return scene_; }

 private:
  Snapshot snapshotHeader() const;                             ///< time, step, dimension and l0 only
  std::vector<std::uint32_t> inIdOrder(bool fluidOnly) const;  ///< particle indices by id
  /// Rejects, before anything is allocated or generated, a scene too large for the simulator: an l0 far too
  /// small for its boxes (the lattice loops would run for hours) or a domain whose neighbour grid or solid
  /// field would not fit in memory. InputError naming the key to change. The grid's margin around the
  /// domain and cell edge (m) as the constructor makes it.
  void checkSize(const std::vector<SolidShape>& solids, double gridMargin, double gridCell) const;
  void generateParticles(const std::vector<SolidShape>& solids);
  /// Outflows remove the fluid inside them, inflows emit the layers that are due (before a step).
  void applyOpenBoundaries(StepReport& report);
  /// Which fluid particles the active inflows drive this step (after the sort).
  void markDriven();
  /// Removes the particles whose `keep` is 0 from every per-particle array.
  void compact(const std::vector<std::uint8_t>& keep);
  void appendParticle(const Vec& x, const Vec& v, ParticleType t);
  void computeWallDensity();
  bool inflowActive(const Inflow& in) const { return time_ >= in.start - 1e-12 && time_ < in.end; }
  Vec drivenVelocity(std::size_t i) const {
    return scene_.inflows[driven_[i] - 1].velocity.template head<Dim>();
  }
  double chooseTimeStep() const;
  /// Sorts the particles into cell order at the predicted positions U* and lists their neighbours there
  /// with a thin skin: every operator after process 1 works at U* (the collisions' small moves are
  /// checked against the skin in step()).
  void sortAndListNeighbours();
  /// Viscosity needs the neighbours at U[n]: the lists of the previous step serve when nothing has moved
  /// further since they were built than their skin allows, and no particle was added or removed; else
  /// they are built again at U[n]. Returns true if they were built again because the moves were longer
  /// than the skin (not for a first step or a changed particle set): the skin is short.
  bool listForViscosity(bool particlesChanged);
  /// Process 1. `sameParticles`: none was added or removed since the last step, whose distance-wall terms
  /// (at its U*, a correction's move from U[n]) then serve the viscous term.
  void predict(double dt, bool sameParticles);
  void collide(double dt);
  /// The lists made good again after the collisions moved particles (see the definition).
  void relistAfterCollisions(double dt, bool skinShort, StepReport& report);
  void computeSourceAndSurface(double dt);
  void joinCandidatesToSeeds();
  void assemble(double dt);
  /// Sets P = 0 for the unknowns that no Dirichlet particle reaches (after assemble).
  void excludeClustersWithoutDirichlet(StepReport& report);
  void solve(StepReport& report);
  void correct(double dt);
  /// bodyForce_ from this step's correction (kinematic bodies).
  void accumulateBodyForces();
  /// The minimum-pressure gradient at fluid particle i, neighbour j's pressure as i sees it given by
  /// pressureOf(pair).
  /// `wall`: a distance wall's terms at i (or null), whose virtual particles have i's pressure plus the
  /// hydrostatic difference (the mirrored walls' Neumann condition).
  template <class PressureOf>
  Vec pressureGradient(std::size_t i, PairRange<Dim> nb, TypeMask mask, const PressureOf& pressureOf,
                       const WallTerms<Dim>* wall = nullptr) const {
    const bool corrected = scene_.gradient == GradientScheme::Corrected;
    double pMin = Ops::neighbourhoodMinimumOf(p_[i], type_, pressureOf, nb, mask);
    if (wall) pMin = std::min(pMin, boundary_->minimumPressure(p_[i], *wall));
    // The wall's share of sum (P_j - P_min) w r / |r|^2 and of the corrective matrix.
    const double scale = Dim / k_.n0Gradient;
    const Vec wallGradient =
        wall ? Vec(scale * boundary_->gradientSum(p_[i], pMin, *wall)) : Vec(Vec::Zero());
    // Corrective matrix (Khayyer & Gotoh 2011): exact for linear pressure fields in any particle
    // arrangement. It removes the spurious shear force of the minimum-pressure term that makes fluid
    // slide down along walls in still water, and gives surface particles their full support.
    if (!corrected) return Ops::gradientOf(type_, pressureOf, pMin, nb, k_.n0Gradient, mask) + wallGradient;
    auto [grad, c] = Ops::gradientAndCorrectionOf(type_, pressureOf, pMin, nb, k_.n0Gradient, mask);
    if (wall) {
      grad += wallGradient;
      c += scale * wall->moment;
    }
    return std::abs(c.determinant()) > kMinCorrectionDeterminant ? Vec(c.inverse() * grad) : grad;
  }
  /// Mirrored walls: the pressure fluid particle i gives its solid neighbour q.j (Boundary.hpp).
  double mirroredPressure(std::size_t i, const PairRef<Dim>& q) const {
    return boundary_->mirroredPressure(p_[i], q.r);
  }
  bool mirroredWalls() const { return boundary_->mirrored(); }
  bool distanceWalls() const { return !boundary_->solidParticles(); }
  /// The solids' signed distance at x (m, positive in the fluid; +infinity with none) and outward normal:
  /// the tank's and obstacles' exact one and the meshes' sampled one, the nearest.
  /// The meshes' normal (six samples of their field) only where their distance is below `normalWithin`.
  double solidDistance(const Vec& x, Vec& normal,
                       double normalWithin = std::numeric_limits<double>::infinity()) const {
    double phi = solidBoxes_.distance(x, normal);
    if (!solidField_.empty()) {
      const double mesh = solidField_.value(x);
      if (mesh < phi) {
        phi = mesh;
        normal = mesh < normalWithin ? solidField_.normal(x) : Vec(Vec::Zero());
      }
    }
    return phi;
  }
  /// The particles that get neighbour lists: mirrored walls leave the system and read nothing.
  TypeMask listCentres() const { return mirroredWalls() ? maskOf(ParticleType::Fluid) : kPressureTypes; }
  /// p_, with mirrored walls given the pressure their fluid neighbours see at them.
  std::vector<double> pressureForOutput() const;
  void checkState() const;
  /// Stops the run, the state as the last step left it, when a fluid particle's moved position U* is not
  /// finite or lies beyond the neighbour grid (the domain and its margin): binning it would index outside
  /// the grid. A step too large for the flow gets there (a fixed step of 4 ms in the 2D dam break: 124 m/s
  /// at t = 0.13 s). `stage` says what moved it.
  void checkMoved(const char* stage) const;
  /// The failure of a fluid particle at `x` outside the domain (or the grid), `when` after "left the
  /// domain" (empty, or " in the prediction,").
  [[noreturn]] void failLeftDomain(std::size_t i, const std::string& when, const Vec& x, double speed) const;
  /// A fluid particle that came closer to a solid's surface than its margin, or past it (a thin, fast
  /// sheet can pass between wall particles, which only repel through pressure and collision; at a large
  /// step a tank's corner particle can sink through its floor), is put back on the margin and loses its
  /// velocity into the solid; once per axis, for corners. The margin is the tank's and obstacles' faces
  /// themselves (water sits l0/2 in front of them, and the guard only stops what passes), the meshes'
  /// kSolidMargin.
  [[gnu::noinline]] void keepOutOfSolids(std::size_t i) {
    for (int push = 0; push < Dim; ++push) {
      Vec n = Vec::Zero();
      double past = solidBoxes_.clear(x_[i]) ? -1.0 : -solidBoxes_.distance(x_[i], n);  // past the margin, m
      if (!solidField_.empty()) {
        const double mesh = kSolidMargin * l0_ - solidField_.value(x_[i]);
        if (mesh > past) {
          past = mesh;
          n = solidField_.normal(x_[i]);
        }
      }
      if (!(past > 0.0) || n.isZero()) return;
      x_[i] += past * n;
      const double into = v_[i].dot(n);
      if (into < 0) v_[i] -= (1.0 + scene_.restitution) * into * n;
    }
  }
  /// Particle i's velocity change from its collision with j (r = U*_j - U*_i), or zero: where the two
  /// are closer than the collision distance and approaching at U*, or came that close during the step
  /// and were past each other by its end (a pair meets at up to twice the fastest speed: 0.6 l0 in a step
  /// at Courant 0.3), the collision they were heading into, along their line at the step's start. Pairs
  /// further apart than sqrt(reach2) can have neither.
  Vec collisionOf(std::size_t i, std::uint32_t j, const Vec& r, double dt, double dc2, double reach2,
                  double e) const {
    const double r2 = r.squaredNorm();
    if (r2 >= reach2 || r2 == 0.0) return Vec::Zero();
    // U* - U = dt V* for every particle (solids: 0), so the pair's start is r0 = r + dt (V*_i - V*_j);
    // on the straight paths between, the closest approach is inside the step where the pair approached
    // at its start and separates at its end, at the distance |r|^2 - (r.rel)^2 / |rel|^2 from the line.
    const Vec relative = vStar_[i] - vStar_[j];
    const double s = r.dot(relative), q = relative.squaredNorm();
    Vec unit;
    if (r2 < dc2 && s > 0.0)
      unit = r / std::sqrt(r2);
    else if ((s < 0.0) & (s + dt * q > 0.0) & (r2 * q - s * s < dc2 * q))
      unit = (r + dt * relative).normalized();
    else
      return Vec::Zero();
    const double approach = relative.dot(unit);
    if (approach <= 0.0) return Vec::Zero();
    const double share = type_[j] == ParticleType::Fluid && !driven_[j] ? 0.5 : 1.0;
    return -share * (1.0 + e) * approach * unit;
  }
  NeighbourRange neighbours(std::size_t i) const { return nb_.of(i); }
  /// Room for the pairs of this step's lists, and no pairs yet.
  void preparePairs();
  /// Collects the pairs of particle i at `positions` (both lists), after preparePairs().
  void collectPairsOf(std::size_t i, const std::vector<Vec>& positions);
  PairRange<Dim> pairs(std::size_t i) const { return {pairs_, nb_.offsets[i], pairCount_[i]}; }
  LaplacianPairRange<Dim> laplacianPairs(std::size_t i) const {
    return {pairs_, nb_.offsets[i], laplacianPairCount_[i]};
  }
  [[noreturn]] void fail(std::size_t i, const std::string& quantity, const std::string& detail) const {
    throw SimulationFailure(step_ + 1, time_, i == kNone ? SimulationFailure::kNoParticle : id_[i], quantity,
                            detail);
  }

  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  static constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();
  /// Below this determinant (1 on a full lattice) the neighbourhood is too one-sided for the corrective
  /// matrix: its inverse would amplify noise (seen as spray shot out of tank corners in 3D); the
  /// uncorrected gradient is used there.
  static constexpr double kMinCorrectionDeterminant = 0.3;
  /// Lattice sites closer than this (in l0) outside a mesh's surface are solid: the tank's convention
  /// (wall centres l0/2 behind the surface, water l0/2 in front) for surfaces between sites, and a layer
  /// for thin parts. Fluid is kept this far (in l0) from a mesh's surface (keepOutOfSolids).
  static constexpr double kSolidMargin = 0.25;
  /// Fluid is kept this far (in l0) from a moving body's surface (keepOutOfMovingSolids): the collisions
  /// act within DistanceWallModel::kCollision of it.
  static constexpr double kWallGuard = 0.05;
  /// The solid field's sample spacing, in l0.
  static constexpr double kSolidFieldSpacing = 0.5;
  /// Size limits (checkSize): particles, with 32-bit neighbour lists of up to 128 entries a particle; cells
  /// of the neighbour grid and samples of the solid field.
  static constexpr std::size_t kMaxParticles = std::size_t{1} << 25;
  static constexpr std::size_t kMaxGridCells = std::size_t{1} << 28;
  Scene scene_;
  double l0_;
  double reGrad_, reLap_, reMax_;  // m
  KernelConstants k_;
  Vec gravity_;
  Vec domainMin_, domainMax_;
  std::unique_ptr<NeighbourGrid<Dim>> grid_;
  NeighbourLists nb_;
  double listRadius_ = 0.0;
  bool listsBuilt_ = false;
  std::vector<Vec> listPositions_;  // where the lists were built (viscous scenes)
  std::unique_ptr<PressureSolver> solver_;

  // Particle state, stored in cell order (re-sorted every step).
  std::vector<Vec> x_, v_;
  std::vector<double> p_, n_;
  std::vector<double> rho_;  // density carried by continuity (deformation estimate), kg/m^3
  // Wall particles: the number density that walls and dummies give them, fixed since neither moves. A
  // wall with no fluid within a list radius has this one and nothing else, so it needs no list.
  std::vector<double> wallDensity_;
  std::vector<ParticleType> type_;
  std::vector<std::uint32_t> id_;
  std::vector<std::uint8_t> surface_;
  std::vector<std::uint8_t> changed_, affected_;  // by the last collision pass, and their neighbours
  std::vector<std::uint32_t> movers_;             // moved past half the skin in the collisions
  std::vector<std::uint8_t> driven_;  // 1 + index of the inflow moving the particle this step, or 0
  std::vector<double> inflowTravel_;  // per inflow: distance its newest layer has moved, m
  std::uint32_t nextId_ = 0;
  SolidField<Dim> solidField_;  // the meshes' distance, when the scene has meshes
  SolidBoxes<Dim> solidBoxes_;  // the tank's and the box obstacles' distance
  std::unique_ptr<Boundary<Dim>> boundary_;  // how the solids act on the water (Boundary.hpp)
  // Distance walls: this step's terms of the fluid particles near a solid, at U* (wallNear_ says which
  // entries are this step's).
  std::vector<WallTerms<Dim>> wallTerms_;
  std::vector<std::uint8_t> wallNear_;
  // Kinematic bodies (distance walls): the force the water put on each body (N; N/m in 2D) at the last
  // step.
  std::vector<Vec> bodyForce_;
  double bodyForceScale_ = 0.0;  // l0^Dim (Dim / n0) / kappa (accumulateBodyForces)
  Eigen::Vector3d latticeOrigin_ = Eigen::Vector3d::Zero();

  // Work arrays of one step.
  std::vector<Vec> xStar_, vStar_, dv_, passDv_;  // passDv_: one collision pass's changes
  std::vector<double> source_, rhoStar_;
  PairStore<Dim> pairs_;  // pairs of i at nb_.offsets[i] .. + pairCount_[i] (laplacianPairCount_[i])
  std::vector<std::uint32_t> pairCount_, laplacianPairCount_;
  enum class Role : std::uint8_t { Unknown, Dirichlet, Excluded };
  std::vector<Role> role_;  // in this step's pressure system
  // Free-surface candidates above seed_beta n0 (joinCandidatesToSeeds), and those found joined to a seed.
  static constexpr std::uint8_t kNotCandidate = 0, kCandidate = 1, kJoined = 2;
  std::vector<std::uint8_t> candidate_;
  std::vector<std::uint32_t> joined_;
  std::vector<int> row_;  // unknown index, or -1
  std::vector<std::uint32_t> rowParticle_;
  std::vector<std::uint8_t> touchesDirichlet_;  // per row: a Dirichlet particle in Laplacian reach
  std::vector<std::uint32_t> queue_;            // excludeClustersWithoutDirichlet's walk
  std::vector<std::uint8_t> reached_;
  SparseMatrix a_;
  Eigen::VectorXd b_, solution_;
  std::vector<std::uint32_t> order_;
  std::vector<Vec> scratchVec_;  // for the re-sort
  std::vector<double> scratchDouble_;
  std::vector<ParticleType> scratchType_;
  std::vector<std::uint32_t> scratchId_;
  std::vector<std::uint8_t> scratchType2_;
  // Skin of the lists at U*, in l0, which covers the collisions' moves (and, in viscous scenes, the
  // correction's until the next step's viscosity): widened after a step that had to list again
  // (splashing flows move particles further in their collisions), narrowed slowly while none has to.
  double predictedSkin_ = 0.1;
  /// l0: the list's skin without viscosity (relistAfterCollisions).
  static constexpr double kLocalSkin = 0.1;

  double time_ = 0.0;
  std::int64_t step_ = 0;
  std::size_t counts_[3] = {0, 0, 0};
  PhaseTimes times_;
};

}  // namespace mpscave::sim::detail
