// The MPS time step (docs/method.md). One code base for Dim = 2 and Dim = 3.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/NeighbourGrid.hpp"
#include "mpscave/sim/PressureSolver.hpp"
#include "mpscave/sim/Simulation.hpp"

#include "CellCorners.hpp"
#include "DistanceWalls.hpp"
#include "Parallel.hpp"
#include "SolidBoxes.hpp"

namespace mpscave::sim {

const char* PhaseTimes::name(int phase) {
  static const char* names[] = {"neighbours", "number_density", "viscosity",
                                "assembly",   "solve",          "correction"};
  return phase >= 0 && phase < Count ? names[phase] : "?";
}

namespace {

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

/// The scene meshes' signed distance (the smallest over the shapes), sampled once on a regular grid of
/// spacing h over the domain, so that the step can keep fluid out of them without calling back into the
/// shapes: trilinear values, central-difference normals.
template <int Dim>
class SolidField {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;
  SolidField() = default;
  SolidField(const std::vector<SolidShape>& shapes, const Box& domain, double h) : h_(h) {
    lower_ = domain.min.head<Dim>();
    std::size_t total = 1;
    for (int a = 0; a < Dim; ++a) {
      size_[a] = static_cast<long>(std::ceil((domain.max[a] - domain.min[a]) / h)) + 2;
      total *= static_cast<std::size_t>(size_[a]);
    }
    phi_.assign(total, kFar);
    for (const auto& shape : shapes) {
      long lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
      for (int a = 0; a < Dim; ++a) {
        lo[a] = std::max(0L, static_cast<long>(std::floor((shape.bounds.min[a] - lower_[a]) / h)));
        hi[a] = std::min(size_[a] - 1, static_cast<long>(std::ceil((shape.bounds.max[a] - lower_[a]) / h)));
      }
      tbb::parallel_for(lo[Dim - 1], hi[Dim - 1] + 1, [&](long top) {
        long idx[3] = {0, 0, 0};
        idx[Dim - 1] = top;
        const long zLo = Dim == 3 ? lo[1] : 0, zHi = Dim == 3 ? hi[1] : 0;
        for (long m = zLo; m <= zHi; ++m) {
          if (Dim == 3) idx[1] = m;
          for (idx[0] = lo[0]; idx[0] <= hi[0]; ++idx[0]) {
            Eigen::Vector3d p = Eigen::Vector3d::Zero();
            for (int a = 0; a < Dim; ++a) p[a] = lower_[a] + idx[a] * h;
            float& v = phi_[flat(idx)];
            v = std::min(v, static_cast<float>(shape.distance(p)));
          }
        }
      });
    }
  }
  bool empty() const { return phi_.empty(); }

  /// Signed distance at x (m); kFar outside the grid.
  double value(const Vec& x) const {
    long base[3] = {0, 0, 0};
    double f[3] = {0, 0, 0};
    for (int a = 0; a < Dim; ++a) {
      const double c = (x[a] - lower_[a]) / h_;
      base[a] = static_cast<long>(std::floor(c));
      if (base[a] < 0 || base[a] + 1 >= size_[a]) return kFar;
      f[a] = c - static_cast<double>(base[a]);
    }
    double sum = 0.0;
    forEachCellCorner<Dim>(base, f, [&](const long* idx, double w) { sum += w * phi_[flat(idx)]; });
    return sum;
  }
  /// Outward unit normal at x (gradient of the distance), zero where it is flat.
  Vec normal(const Vec& x) const {
    Vec g;
    for (int a = 0; a < Dim; ++a) {
      Vec d = Vec::Zero();
      d[a] = 0.5 * h_;
      g[a] = value(x + d) - value(x - d);
    }
    const double n = g.norm();
    return n > 0 ? Vec(g / n) : Vec(Vec::Zero());
  }

  static constexpr float kFar = 1e30f;

 private:
  std::size_t flat(const long* idx) const {
    std::size_t k = 0;
    for (int a = Dim - 1; a >= 0; --a)
      k = k * static_cast<std::size_t>(size_[a]) + static_cast<std::size_t>(idx[a]);
    return k;
  }
  Vec lower_ = Vec::Zero();
  double h_ = 1.0;
  long size_[3] = {1, 1, 1};
  std::vector<float> phi_;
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
  /// The minimum-pressure gradient at fluid particle i, neighbour j's pressure as i sees it given by
  /// pressureOf(pair).
  /// `wall`: a distance wall's terms at i (or null), whose virtual particles have i's pressure plus the
  /// hydrostatic difference (the mirrored walls' Neumann condition).
  template <class PressureOf>
  Vec pressureGradient(std::size_t i, PairRange<Dim> nb, TypeMask mask, const PressureOf& pressureOf,
                       const WallTerms<Dim>* wall = nullptr) const {
    const bool corrected = scene_.gradient == GradientScheme::Corrected;
    double pMin = Ops::neighbourhoodMinimumOf(p_[i], type_, pressureOf, nb, mask);
    if (wall) pMin = std::min(pMin, wallMinimumPressure(i, *wall));
    // sum over the wall of (P_i + rho0 g.r - P_min) w r / |r|^2, and its share of the corrective matrix.
    const double scale = Dim / k_.n0Gradient;
    const Vec wallGradient = wall
                                 ? Vec(scale * ((p_[i] - pMin) * wall->gradient +
                                                wetShare(i, *wall) * scene_.rho0 * (wall->moment * gravity_)))
                                 : Vec(Vec::Zero());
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
  /// Mirrored walls: the pressure fluid particle i gives its solid neighbour q.j, its own plus the
  /// hydrostatic difference, and zero (the air's) where that would be negative: above the water, the
  /// extrapolation would give the dry walls a suction that draws the water up along them.
  double mirroredPressure(std::size_t i, const PairRef<Dim>& q) const {
    return std::max(0.0, p_[i] + hydrostaticDifference(q.r));
  }
  /// The share of a distance wall's virtual particles whose mirrored pressure P_i + rho0 g.r is not below
  /// zero, where it would be clamped as the mirrored walls clamp it (the dry wall above the water sees the
  /// air; its suction would draw the water up along it): those above particle i, about (1 - n.up) / 2 of
  /// a flat wall's, are wet up to the height P_i / (rho0 g), of the gradient radius.
  double wetShare(std::size_t i, const WallTerms<Dim>& wall) const {
    const double g = gravity_.norm();
    if (g == 0.0) return 1.0;
    const double above = 0.5 * (1.0 + wall.normal.dot(gravity_) / g);
    const double wet = std::clamp(p_[i] / (scene_.rho0 * g * reGrad_), 0.0, 1.0);
    return 1.0 - above * (1.0 - wet);
  }
  /// The smallest mirrored pressure among a distance wall's virtual particles within the gradient radius,
  /// max(0, P_i - rho0 g h) with h the height above particle i of the highest of them (a flat wall's
  /// particles l0/2 and more behind its surface): the minimum-pressure gradient's reference takes it as it
  /// takes a mirrored wall particle's.
  double wallMinimumPressure(std::size_t i, const WallTerms<Dim>& wall) const {
    const double g = gravity_.norm();
    if (g == 0.0) return p_[i];
    const double c = -wall.normal.dot(gravity_) / g;  // n.up
    const double behind = wall.distance + 0.5 * l0_;
    const double height =
        c * reGrad_ <= -behind
            ? reGrad_
            : -behind * c + std::sqrt(std::max(0.0, 1.0 - c * c)) *
                                std::sqrt(std::max(0.0, reGrad_ * reGrad_ - behind * behind));
    return std::max(0.0, p_[i] - scene_.rho0 * g * height);
  }
  /// rho0 g.r: the hydrostatic pressure difference over r (m), Pa.
  double hydrostaticDifference(const Vec& r) const { return scene_.rho0 * gravity_.dot(r); }
  bool mirroredWalls() const { return scene_.wallPressure == WallPressure::Mirrored; }
  bool distanceWalls() const { return scene_.walls == WallModel::Distance; }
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
  /// Distance walls: the distance from a solid, in l0, within which a fluid particle approaching it collides.
  /// Distance walls: fluid particles approaching a solid collide with it within this distance, in l0 (a
  /// tenth: at a quarter, the still-water tests' free surface moved 0.55 % of H instead of 0.33 %).
  static constexpr double kWallCollision = 0.1;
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
  DistanceWalls<Dim> walls_;    // distance walls: the solids' terms in the operators
  // Distance walls: this step's terms of the fluid particles near a solid, at U* (wallNear_ says which
  // entries are this step's).
  std::vector<WallTerms<Dim>> wallTerms_;
  std::vector<std::uint8_t> wallNear_;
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
  std::vector<int> row_;    // unknown index, or -1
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

template <int Dim>
MpsSimulation<Dim>::MpsSimulation(const Scene& scene, const std::vector<SolidShape>& solids)
    : scene_(scene), l0_(scene.l0) {
  if (solids.size() != scene.meshes.size())
    throw std::invalid_argument("Simulation::create: the scene has " + std::to_string(scene.meshes.size()) +
                                " meshes but " + std::to_string(solids.size()) +
                                " solid shapes were given (build them with app::sceneSolids)");
  reGrad_ = scene.reGradient * l0_;
  reLap_ = scene.reLaplacian * l0_;
  reMax_ = std::max(reGrad_, reLap_);
  k_ = computeKernelConstants<Dim>(l0_, reGrad_, reLap_);
  gravity_ = scene.gravity.head<Dim>();
  domainMin_ = scene.domain.min.head<Dim>();
  domainMax_ = scene.domain.max.head<Dim>();
  const double margin = reMax_ + 2 * l0_;
  // Cells of half the list radius (sortAndListNeighbours follows the radius): fewer candidates per
  // particle than cells of the full radius, and a cell order closer to lexicographic, which the
  // incomplete Cholesky factor likes (fewer iterations).
  const double cell = 0.5 * (reMax_ + predictedSkin_ * l0_);
  checkSize(solids, margin, cell);
  grid_ = std::make_unique<NeighbourGrid<Dim>>(domainMin_ - Vec::Constant(margin),
                                               domainMax_ + Vec::Constant(margin), cell);
  solver_ = makePressureSolver(scene.solver, scene.tolerance, scene.maxIterations);
  pairs_.oneWeight = reGrad_ == reLap_;
  inflowTravel_.assign(scene.inflows.size(), l0_);  // the first layer is due when an inflow starts
  generateParticles(solids);
  computeWallDensity();
  if (!solids.empty()) solidField_ = SolidField<Dim>(solids, scene.domain, kSolidFieldSpacing * l0_);
  const Tank* tank = scene.tank ? &*scene.tank : nullptr;
  // Distance walls: the tank's walls thick enough that no fluid particle's radius reaches through them.
  const double thickness = !tank             ? 0.0
                           : distanceWalls() ? std::ceil(reMax_ / l0_ + 2.0) * l0_
                                             : tank->solidLayers() * l0_;
  solidBoxes_ = SolidBoxes<Dim>(tank, thickness, scene.obstacles);
  if (distanceWalls() && (tank || !scene.obstacles.empty() || !solids.empty()))
    walls_ = DistanceWalls<Dim>([this](const Vec& x, Vec& n) { return solidDistance(x, n); }, domainMin_,
                                domainMax_, Vec(latticeOrigin_.head<Dim>() + Vec::Constant(0.5 * l0_)), l0_,
                                reGrad_, reLap_);
}

template <int Dim>
void MpsSimulation<Dim>::checkSize(const std::vector<SolidShape>& solids, double gridMargin,
                                   double gridCell) const {
  // Counted in floating point: an absurd scene must not overflow the count itself.
  auto span = [&](const Box& b, double grow, double spacing, double extra) {
    double n = 1.0;
    for (int a = 0; a < Dim; ++a) n *= std::max(0.0, b.max[a] - b.min[a] + 2.0 * grow) / spacing + extra;
    return n;
  };
  auto count = [](double n) {  // a whole number, or to two digits past a billion
    std::ostringstream s;
    if (n < 1e9)
      s << static_cast<long long>(n);
    else
      s << std::setprecision(2) << n;
    return s.str();
  };
  const std::string spacing = [&] {
    std::ostringstream s;
    s << l0_;
    return s.str();
  }();
  // Lattice sites the generator visits (an upper bound on the particles): forLattice's ranges.
  double sites = 0.0;
  for (const auto& f : scene_.fluid) sites += span(f.box, 0.0, l0_, 3.0);
  if (scene_.tank) sites += span(scene_.tank->inner, scene_.tank->solidLayers() * l0_, l0_, 3.0);
  for (const auto& o : scene_.obstacles) sites += span(o, 0.0, l0_, 3.0);
  for (const auto& shape : solids) sites += span(shape.bounds, 0.0, l0_, 3.0);
  if (sites > static_cast<double>(kMaxParticles))
    throw InputError(scene_.file, "/l0",
                     "at l0 = " + spacing + " m the scene's fluid, walls and solids span " + count(sites) +
                         " lattice sites; the simulator takes at most " + count(kMaxParticles) +
                         " particles (its neighbour lists index in 32 bits): make l0 larger");
  // The neighbour grid holds six bytes a cell; the solid field (SolidField), for meshes, a float every l0/2.
  const double gridCells = span(scene_.domain, gridMargin, gridCell, 2.0);
  if (gridCells > static_cast<double>(kMaxGridCells))
    throw InputError(scene_.file, "/domain",
                     "the neighbour grid over the domain would have " + count(gridCells) +
                         " cells at l0 = " + spacing + " m; at most " + count(kMaxGridCells) +
                         " (1.5 GiB): make the domain smaller or l0 larger");
  const double samples = span(scene_.domain, 0.0, kSolidFieldSpacing * l0_, 3.0);
  if (!solids.empty() && samples > static_cast<double>(kMaxGridCells))
    throw InputError(scene_.file, "/domain",
                     "the meshes' distance field over the domain would have " + count(samples) +
                         " samples (every l0/2); at most " + count(kMaxGridCells) +
                         " (1 GiB): make the domain smaller or l0 larger");
}

template <int Dim>
void MpsSimulation<Dim>::generateParticles(const std::vector<SolidShape>& solids) {
  // Lattice x = origin + (i + 1/2) l0, anchored at the tank's inner corner (or the first fluid box, or the
  // domain's corner).
  latticeOrigin_ = scene_.tank             ? scene_.tank->inner.min
                   : !scene_.fluid.empty() ? scene_.fluid.front().box.min
                                           : scene_.domain.min;
  const Eigen::Vector3d origin = latticeOrigin_;
  using Key = std::tuple<long, long, long>;
  auto latticeRange = [&](const Box& b, int axis, double grow) {
    const long lo = static_cast<long>(std::floor((b.min[axis] - grow - origin[axis]) / l0_)) - 1;
    const long hi = static_cast<long>(std::ceil((b.max[axis] + grow - origin[axis]) / l0_)) + 1;
    return std::make_pair(lo, hi);
  };
  auto forLattice = [&](const Box& b, double grow, auto&& f) {
    const auto rx = latticeRange(b, 0, grow), ry = latticeRange(b, 1, grow);
    const auto rz = Dim == 3 ? latticeRange(b, 2, grow) : std::make_pair(0L, 0L);
    for (long k = rz.first; k <= rz.second; ++k)
      for (long j = ry.first; j <= ry.second; ++j)
        for (long i = rx.first; i <= rx.second; ++i) {
          Eigen::Vector3d p = origin + l0_ * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          if (Dim == 2) p[2] = 0.0;
          f(Key{i, j, k}, p);
        }
  };
  auto inside = [&](const Box& b, const Eigen::Vector3d& p) {
    for (int a = 0; a < Dim; ++a)
      if (p[a] < b.min[a] || p[a] >= b.max[a]) return false;
    return true;
  };

  // Inside a solid mesh or within l0/4 of it: a solid site (see below), never water.
  auto inSolid = [&](const Eigen::Vector3d& p) {
    for (const auto& s : solids)
      if (inside(s.bounds, p) && s.distance(p) < kSolidMargin * l0_) return true;
    return false;
  };
  std::vector<Vec> fx, fv;
  for (const auto& f : scene_.fluid)
    forLattice(f.box, 0.0, [&](const Key&, const Eigen::Vector3d& p) {
      if (inside(f.box, p) && !inSolid(p)) {
        fx.push_back(p.head<Dim>());
        fv.push_back(f.velocity.head<Dim>());
      }
    });

  // Solid particles by lattice site; a wall site wins over a dummy site where solids meet.
  std::map<Key, std::pair<ParticleType, Vec>> solid;
  auto addSolid = [&](const Key& key, const Eigen::Vector3d& p, ParticleType t) {
    auto it = solid.find(key);
    if (it == solid.end())
      solid.emplace(key, std::make_pair(t, Vec(p.head<Dim>())));
    else if (t == ParticleType::Wall)
      it->second.first = t;
  };
  const bool solidParticles = !distanceWalls();
  if (scene_.tank && solidParticles) {
    const Tank& t = *scene_.tank;
    const double thickness = t.solidLayers() * l0_;
    forLattice(t.inner, thickness, [&](const Key& key, const Eigen::Vector3d& p) {
      double outward = 0.0;
      for (int a = 0; a < Dim; ++a) {
        const double below = t.inner.min[a] - p[a], above = p[a] - t.inner.max[a];
        if ((below > 0 && t.isOpen(a, false, Dim)) || (above > 0 && t.isOpen(a, true, Dim))) return;
        outward = std::max({outward, below, above});
      }
      if (outward <= 0.0) return;
      const int layer = static_cast<int>(std::ceil(outward / l0_ - 1e-9));
      if (layer <= t.wallLayers)
        addSolid(key, p, ParticleType::Wall);
      else if (layer <= t.solidLayers())
        addSolid(key, p, ParticleType::Dummy);
    });
  }
  const int wallLayers = scene_.tank ? scene_.tank->wallLayers : 2;
  const int dummyLayers = scene_.tank ? scene_.tank->dummyLayers : 2;
  for (const auto& o : scene_.obstacles)
    forLattice(o, 0.0, [&](const Key& key, const Eigen::Vector3d& p) {
      if (!inside(o, p) || !solidParticles) return;
      double depth = std::numeric_limits<double>::infinity();
      for (int a = 0; a < Dim; ++a) depth = std::min({depth, p[a] - o.min[a], o.max[a] - p[a]});
      const int layer = static_cast<int>(std::ceil(depth / l0_ - 1e-9));
      if (layer <= wallLayers)
        addSolid(key, p, ParticleType::Wall);
      else if (layer <= wallLayers + dummyLayers)
        addSolid(key, p, ParticleType::Dummy);
    });

  // Meshes: sites inside or within l0/4 of the surface are solid (so a part at least l0/2 thick keeps a
  // layer), the first wall_layers layers of l0 walls, then dummies; deeper sites are not needed, nor
  // sites outside the domain (a room's walls above the water's reach).
  for (const auto& shape : solids)
    forLattice(shape.bounds, 0.0, [&](const Key& key, const Eigen::Vector3d& p) {
      if (!inside(shape.bounds, p) || !inside(scene_.domain, p) || !solidParticles) return;
      const double phi = shape.distance(p);
      if (!(phi < kSolidMargin * l0_)) return;
      const int layer = std::max(1, static_cast<int>(std::ceil((kSolidMargin * l0_ - phi) / l0_ - 1e-9)));
      if (layer <= shape.wallLayers)
        addSolid(key, p, ParticleType::Wall);
      else if (layer <= shape.wallLayers + shape.dummyLayers)
        addSolid(key, p, ParticleType::Dummy);
    });
  for (std::size_t k = 0; k < scene_.inflows.size(); ++k)
    for (const auto& [key, s] : solid) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p.head<Dim>() = s.second;
      if (inside(scene_.inflows[k].zone, p))
        throw InputError(scene_.file, "/inflow/" + std::to_string(k),
                         "the inflow zone overlaps solid particles (a wall, obstacle or mesh) near (" +
                             std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
                             std::to_string(p.z()) + "); move it into the open");
    }

  for (std::size_t i = 0; i < fx.size(); ++i) {
    x_.push_back(fx[i]);
    v_.push_back(fv[i]);
    type_.push_back(ParticleType::Fluid);
  }
  for (ParticleType t : {ParticleType::Wall, ParticleType::Dummy})
    for (const auto& [key, s] : solid)
      if (s.first == t) {
        x_.push_back(s.second);
        v_.push_back(Vec::Zero());
        type_.push_back(t);
      }
  const std::size_t n = x_.size();
  for (ParticleType t : type_) ++counts_[static_cast<int>(t)];
  id_.resize(n);
  for (std::size_t i = 0; i < n; ++i) id_[i] = static_cast<std::uint32_t>(i);
  nextId_ = static_cast<std::uint32_t>(n);
  p_.assign(n, 0.0);
  n_.assign(n, 0.0);
  rho_.assign(n, scene_.rho0);
  surface_.assign(n, 0);  // recomputed every step before use, so never permuted
  for (std::size_t i = 0; i < n; ++i)
    if (!grid_->contains(x_[i])) fail(i, "position", "initial particle outside the domain");
}

template <int Dim>
void MpsSimulation<Dim>::computeWallDensity() {
  NeighbourLists lists;
  grid_->buildLists(x_, type_, maskOf(ParticleType::Wall), reGrad_, lists);
  wallDensity_.assign(x_.size(), k_.n0Gradient);
  parallelFor(x_.size(), [&](std::size_t i) {
    if (type_[i] != ParticleType::Wall) return;
    double n = 0.0;
    for (std::uint32_t j : lists.of(i))
      if (type_[j] != ParticleType::Fluid) n += weight((x_[j] - x_[i]).norm(), reGrad_);
    wallDensity_[i] = n;
  });
}

template <int Dim>
void MpsSimulation<Dim>::appendParticle(const Vec& x, const Vec& v, ParticleType t) {
  x_.push_back(x);
  v_.push_back(v);
  p_.push_back(0.0);
  n_.push_back(k_.n0Gradient);
  wallDensity_.push_back(k_.n0Gradient);
  rho_.push_back(scene_.rho0);
  type_.push_back(t);
  id_.push_back(nextId_++);
  surface_.push_back(0);
  ++counts_[static_cast<int>(t)];
}

template <int Dim>
void MpsSimulation<Dim>::compact(const std::vector<std::uint8_t>& keep) {
  auto apply = [&](auto& v) {
    std::size_t out = 0;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (keep[i]) v[out++] = v[i];
    v.resize(out);
  };
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (!keep[i]) --counts_[static_cast<int>(type_[i])];
  apply(x_);
  apply(v_);
  apply(p_);
  apply(n_);
  apply(wallDensity_);
  apply(rho_);
  apply(type_);
  apply(id_);
  apply(surface_);
}

template <int Dim>
void MpsSimulation<Dim>::applyOpenBoundaries(StepReport& report) {
  auto insideBox = [](const Box& b, const Vec& x) {
    for (int a = 0; a < Dim; ++a)
      if (x[a] < b.min[a] || x[a] >= b.max[a]) return false;
    return true;
  };
  if (!scene_.outflows.empty()) {
    std::vector<std::uint8_t> keep(x_.size(), 1);
    for (std::size_t i = 0; i < x_.size(); ++i)
      if (type_[i] == ParticleType::Fluid)
        for (const Box& b : scene_.outflows)
          if (insideBox(b, x_[i])) {
            keep[i] = 0;
            ++report.removed;
            break;
          }
    if (report.removed) compact(keep);
  }
  for (std::size_t k = 0; k < scene_.inflows.size(); ++k) {
    const Inflow& in = scene_.inflows[k];
    if (!inflowActive(in)) continue;
    int axis = 0;
    while (in.velocity[axis] == 0.0) ++axis;
    const double sign = in.velocity[axis] > 0 ? 1.0 : -1.0;
    const double face = sign > 0 ? in.zone.min[axis] : in.zone.max[axis];
    const Vec u = in.velocity.head<Dim>();
    // Lattice sites of the face (the scene's lattice across it).
    long lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    for (int a = 0; a < Dim; ++a) {
      if (a == axis) continue;
      lo[a] = static_cast<long>(std::ceil((in.zone.min[a] - latticeOrigin_[a]) / l0_ - 0.5));
      hi[a] = static_cast<long>(std::ceil((in.zone.max[a] - latticeOrigin_[a]) / l0_ - 0.5)) - 1;
    }
    while (inflowTravel_[k] >= l0_ * (1.0 - 1e-9)) {
      inflowTravel_[k] -= l0_;
      // The layer due now has moved the leftover distance since it was due.
      const double along = face + sign * (0.5 * l0_ + std::max(inflowTravel_[k], 0.0));
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long i = lo[0]; i <= hi[0]; ++i)
          for (long m = lo[2]; m <= hi[2]; ++m) {
            Vec x;
            const long idx[3] = {i, j, m};
            for (int a = 0; a < Dim; ++a) x[a] = a == axis ? along : latticeOrigin_[a] + (idx[a] + 0.5) * l0_;
            appendParticle(x, u, ParticleType::Fluid);
            ++report.emitted;
          }
    }
  }
  // checkSize bounds the particles at the start; inflows add more as they run.
  if (x_.size() > kMaxParticles)
    fail(kNone, "particle count",
         "the inflows have brought the particles to " + std::to_string(x_.size()) +
             ", past the simulator's " + std::to_string(kMaxParticles) +
             " (its neighbour lists index in 32 bits): add an outflow or end the "
             "inflows sooner");
}

template <int Dim>
void MpsSimulation<Dim>::markDriven() {
  driven_.assign(x_.size(), 0);
  for (std::size_t k = 0; k < scene_.inflows.size(); ++k) {
    const Inflow& in = scene_.inflows[k];
    if (!inflowActive(in)) continue;
    parallelFor(x_.size(), [&](std::size_t i) {
      if (type_[i] != ParticleType::Fluid) return;
      for (int a = 0; a < Dim; ++a)
        if (x_[i][a] < in.zone.min[a] || x_[i][a] > in.zone.max[a]) return;
      driven_[i] = static_cast<std::uint8_t>(k + 1);
    });
  }
}

template <int Dim>
double MpsSimulation<Dim>::chooseTimeStep() const {
  if (scene_.stepMode == TimeStepMode::Fixed) return scene_.fixedDt;
  const double vmax = std::sqrt(parallelMax(
      x_.size(), [&](std::size_t i) { return type_[i] == ParticleType::Fluid ? v_[i].squaredNorm() : 0.0; }));
  double dt = scene_.maxDt;
  if (vmax > 0) dt = std::min(dt, scene_.courant * l0_ / vmax);
  if (scene_.nu > 0) dt = std::min(dt, scene_.viscousNumber * l0_ * l0_ / scene_.nu);
  // A particle at rest must not fall more than a Courant fraction of l0 in one step under gravity.
  const double g = gravity_.norm();
  if (g > 0) dt = std::min(dt, std::sqrt(2.0 * scene_.courant * l0_ / g));
  return dt;
}

template <int Dim>
void MpsSimulation<Dim>::sortAndListNeighbours() {
  PhaseTimer timer(times_, PhaseTimes::Neighbours);
  // Cells of a little over half the list radius: a search reaches two cells each way, also for a
  // rebuild after the collisions with a radius up to 4 % longer (a skin grown past fixed cells would
  // reach three: 2.7 times the candidates).
  listRadius_ = reMax_ + predictedSkin_ * l0_;
  grid_->setCellSize(0.52 * listRadius_);
  // Re-sort all particle arrays into cell order.
  grid_->computeOrder(xStar_, order_);
  // Into scratch arrays kept from step to step, then swapped: no allocation (and no fresh pages) per step.
  auto permute = [&](auto& v, auto& scratch) {
    scratch.resize(v.size());
    parallelFor(
        order_.size(), [&](std::size_t k) { scratch[k] = v[order_[k]]; }, 4096);
    v.swap(scratch);
  };
  permute(x_, scratchVec_);
  permute(v_, scratchVec_);
  permute(p_, scratchDouble_);
  permute(rho_, scratchDouble_);
  permute(wallDensity_, scratchDouble_);
  permute(type_, scratchType_);
  permute(id_, scratchId_);
  permute(xStar_, scratchVec_);
  permute(vStar_, scratchVec_);
  permute(driven_, scratchType2_);
  grid_->buildLists(xStar_, type_, listCentres(), listRadius_, nb_, maskOf(ParticleType::Wall), true);
  listsBuilt_ = true;
  if (scene_.nu > 0) listPositions_ = xStar_;
}

template <int Dim>
bool MpsSimulation<Dim>::listForViscosity(bool particlesChanged) {
  const bool reusable = listsBuilt_ && !particlesChanged;
  if (reusable) {
    const double moved = std::sqrt(
        parallelMax(x_.size(), [&](std::size_t i) { return (x_[i] - listPositions_[i]).squaredNorm(); }));
    if (reLap_ + 2.0 * moved < listRadius_) return false;
  }
  PhaseTimer timer(times_, PhaseTimes::Neighbours);
  listRadius_ = reLap_;
  grid_->buildLists(x_, type_, listCentres(), listRadius_, nb_, maskOf(ParticleType::Wall));
  return reusable;
}

template <int Dim>
void MpsSimulation<Dim>::preparePairs() {
  // Grown, never shrunk: resizing down and up again every step would value-initialise the tail each time.
  if (pairs_.size() < nb_.indices.size()) pairs_.resize(nb_.indices.size() + nb_.indices.size() / 4);
  pairCount_.assign(x_.size(), 0);
  laplacianPairCount_.assign(x_.size(), 0);
}

template <int Dim>
void MpsSimulation<Dim>::collectPairsOf(std::size_t i, const std::vector<Vec>& positions) {
  const PairCounts counts =
      Ops::collectPairs(i, positions, neighbours(i), reGrad_, reLap_, pairs_, nb_.offsets[i]);
  pairCount_[i] = static_cast<std::uint32_t>(counts.gradient);
  laplacianPairCount_[i] = static_cast<std::uint32_t>(counts.laplacian);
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
      // A distance wall's virtual particles at U[n]: at rest (no-slip), or the particle's velocity with its
      // normal part reversed (free-slip).
      if (!walls_.empty()) {
        WallTerms<Dim> fresh;
        const WallTerms<Dim>* wall = nullptr;
        if (sameParticles && wallNear_.size() == n) {
          if (wallNear_[i]) wall = &wallTerms_[i];
        } else if ((fresh = walls_.at(x_[i])).near) {
          wall = &fresh;
        }
        if (wall) {
          const Vec difference = scene_.wallSlip == WallSlip::NoSlip
                                     ? Vec(-v_[i])
                                     : Vec(-2.0 * v_[i].dot(wall->normal) * wall->normal);
          acc += nu * (2.0 * Dim / (k_.lambda * k_.n0Laplacian)) * wall->laplacianWeight * difference;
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
  const bool walls = !walls_.empty();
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
      // Distance walls, in the first pass: a fluid particle closer to a solid than kWallCollision l0 and
      // approaching it loses its approaching velocity with the same restitution, as against a wall particle.
      // A surface particle (P = 0) feels no pressure from the wall and would drift into it, and into a
      // corner, where it enters the system with the walls' number density (the 2D dam break at l0 =
      // 0.003: a particle 0.1 l0 from both walls of the far corner took 179 kPa and the run blew up).
      if (pass == 0 && walls) {
        Vec normal;
        if (solidDistance(xStar_[i], normal, kWallCollision * l0_) < kWallCollision * l0_) {
          const double into = (vStar_[i] + dv).dot(normal);
          if (into < 0.0) dv -= (1.0 + e) * into * normal;
        }
      }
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

template <int Dim>
void MpsSimulation<Dim>::computeSourceAndSurface(double dt) {
  PhaseTimer timer(times_, PhaseTimes::NumberDensity);
  const std::size_t n = x_.size();
  source_.assign(n, 0.0);
  rhoStar_.resize(n);
  const double rho0 = scene_.rho0, n0 = k_.n0Gradient;
  const double relaxation = scene_.relaxation;
  const double beta = scene_.surfaceBeta, offsetLimit = scene_.surfaceCentroidOffset * l0_;
  const bool needDivergence = scene_.source != PressureSource::Density;
  const double seedBeta = scene_.surfaceSeedBeta;
  preparePairs();
  role_.resize(n);
  candidate_.assign(n, kNotCandidate);
  const bool walls = !walls_.empty();
  if (walls) {
    wallTerms_.resize(n);
    wallNear_.assign(n, 0);
  }
  parallelFor(n, [&](std::size_t i) {
    role_[i] = Role::Excluded;
    if (type_[i] == ParticleType::Dummy || (mirroredWalls() && type_[i] == ParticleType::Wall)) {
      n_[i] = type_[i] == ParticleType::Wall ? wallDensity_[i] : n0;
      surface_[i] = 0;
      return;
    }
    // Collected here, read at once while they are in cache (the pairs of i serve i alone).
    collectPairsOf(i, xStar_);
    const PairRange<Dim> nb = pairs(i);
    const LaplacianPairRange<Dim> wide = laplacianPairs(i);
    // A wall with no fluid within a list radius has no list and is not in the system; its number density,
    // from the walls and dummies alone, still says whether it is surface (P = 0) to the wet walls next
    // to it.
    if (nb.empty() && wide.empty() && type_[i] == ParticleType::Wall) {
      n_[i] = wallDensity_[i];
      surface_[i] = n_[i] < beta * n0;
      if (surface_[i]) role_[i] = Role::Dirichlet;
      return;
    }
    // A distance wall's share, at U* as the pairs (its virtual particles have zero velocity).
    const WallTerms<Dim>* wall = nullptr;
    if (walls && type_[i] == ParticleType::Fluid) {
      wallTerms_[i] = walls_.at(xStar_[i]);
      wallNear_[i] = wallTerms_[i].near;
      if (wallNear_[i]) wall = &wallTerms_[i];
    }
    n_[i] = Ops::numberDensity(type_, nb) + (wall ? wall->numberDensity : 0.0);
    // Free surface (docs/method.md section 4): a candidate has a low number density, confirmed for fluid
    // by a one-sided neighbourhood (wall particles sit on a lattice: their number density alone is
    // reliable). Below seed_beta n0 a candidate is surface at once; above it, only if joined to such a
    // seed through candidates (joinCandidatesToSeeds).
    const bool candidate =
        n_[i] < beta * n0 && (type_[i] != ParticleType::Fluid ||
                              (wall ? Ops::centroidOffset(type_, nb, kAllTypes, wall->sumR, wall->count)
                                    : Ops::centroidOffset(type_, nb))
                                      .norm() > offsetLimit);
    surface_[i] = candidate && n_[i] < seedBeta * n0;
    // Beside a distance wall with no fluid neighbour in the Laplacian radius, a particle is spray on the
    // wall: its number density is the wall's, and as an unknown coupled to nothing but the dry wall its
    // pressure would be its source over a vanishing diagonal (a lone particle in a dam break's far corner
    // took 179 kPa and left at 24 m/s). It is surface.
    if (wall && !surface_[i]) {
      bool alone = true;
      for (auto q = wide.begin(); alone && q != wide.end(); ++q) alone = type_[(*q).j] != ParticleType::Fluid;
      if (alone) surface_[i] = 1;
    }
    candidate_[i] = candidate && !surface_[i] ? kCandidate : kNotCandidate;
    // Role in the pressure system. Surface particles are Dirichlet (P = 0; this includes wall particles
    // above the water line). Wall particles with no fluid within the Laplacian radius take no part, like
    // dummies: they touch no fluid operator.
    bool wet = type_[i] == ParticleType::Fluid;
    for (auto q = wide.begin(); !wet && q != wide.end(); ++q) wet = type_[(*q).j] == ParticleType::Fluid;
    role_[i] = surface_[i] ? Role::Dirichlet : wet ? Role::Unknown : Role::Excluded;
    double divergence = 0.0, rhoStar = rho0 * n_[i] / n0;
    if (scene_.densityEstimate == DensityEstimate::Deformation) {
      Mat g = Ops::velocityGradient(i, type_, vStar_, nb, n0, kPressureTypes);
      if (wall) g -= (Dim / n0) * vStar_[i] * wall->gradient.transpose();
      divergence = g.trace();
      rhoStar = rho_[i] / (Mat::Identity() + dt * g).determinant();  // eq. 22, previous step as reference
    } else if (needDivergence) {
      divergence = Ops::divergence(i, type_, vStar_, nb, n0, kPressureTypes);
      if (wall) divergence -= (Dim / n0) * vStar_[i].dot(wall->gradient);
    }
    rhoStar_[i] = rhoStar;
    switch (scene_.source) {
      case PressureSource::Derived:  // eq. 37
        source_[i] = relaxation * (rho0 - rhoStar) * (1.0 / (dt * dt) + divergence / dt);
        break;
      case PressureSource::Density:  // eq. 34
        source_[i] = relaxation * (rho0 - rhoStar) / (dt * dt);
        break;
      case PressureSource::Divergence:
        source_[i] = rho0 / dt * divergence;
        break;
      case PressureSource::Mixed:  // Tanaka & Masunaga 2010
        source_[i] = rho0 / dt * divergence + scene_.gamma * (rho0 - rhoStar) / (dt * dt);
        break;
    }
  });
  joinCandidatesToSeeds();
}

template <int Dim>
void MpsSimulation<Dim>::joinCandidatesToSeeds() {
  // The free surface's particles are candidates in an unbroken chain, most of them seeds (n < seed_beta
  // n0): in 2D still water at l0 = 0.005 to 0.0125, 67-73 % of the top layer's candidates lie below 0.85
  // n0. A gap inside the water makes candidates too, one to four particles beside it with n from 0.94 to
  // 0.97 n0, joined to no seed; taken as surface (P = 0), each pulled the whole column's pressure down to
  // 24-60 % of rho0 g H for a step (2D still water at the Laplacian radius 2.1 l0). Here they stay in the
  // system, whose source closes the gap. First the candidates next to a seed, in parallel; then,
  // serially, the candidates joined to those (few: most candidates are seeds).
  const std::size_t n = x_.size();
  parallelFor(n, [&](std::size_t i) {
    if (candidate_[i] != kCandidate) return;
    for (const auto& q : pairs(i))
      if (surface_[q.j]) {
        candidate_[i] = kJoined;
        return;
      }
  });
  joined_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (candidate_[i] == kJoined) joined_.push_back(static_cast<std::uint32_t>(i));
  for (std::size_t k = 0; k < joined_.size(); ++k) {
    const std::uint32_t i = joined_[k];
    surface_[i] = 1;
    role_[i] = Role::Dirichlet;
    for (const auto& q : pairs(i))
      if (candidate_[q.j] == kCandidate) {
        candidate_[q.j] = kJoined;
        joined_.push_back(q.j);
      }
  }
}

template <int Dim>
void MpsSimulation<Dim>::excludeClustersWithoutDirichlet(StepReport& report) {
  // A cluster of unknowns with no Dirichlet particle in Laplacian reach makes the matrix singular. Walk
  // the matrix's couplings from the rows next to a Dirichlet particle; the rows not reached get P = 0
  // (their rows become the identity's, with a zero right-hand side: they couple to no reached row, so
  // the rest of the system stays as it is) and are reported.
  const auto rows = static_cast<std::size_t>(a_.rows());
  // Each row enters the queue once: room for all of them, kept from step to step (a growing queue, the
  // 3D dam break's 27,000 rows: 1.1 ms a step, 0.64 ms in place).
  queue_.resize(rows);
  reached_.assign(rows, 0);
  std::uint32_t* queue = queue_.data();
  std::uint8_t* reached = reached_.data();
  std::size_t tail = 0;
  for (std::size_t r = 0; r < rows; ++r)
    if (touchesDirichlet_[r]) {
      reached[r] = 1;
      queue[tail++] = static_cast<std::uint32_t>(r);
    }
  const int* outer = a_.outerIndexPtr();
  const int* inner = a_.innerIndexPtr();
  for (std::size_t k = 0; k < tail && tail < rows; ++k) {
    // The queue jumps through the matrix: fetch the columns of a row a few places ahead.
    if (k + 8 < tail) __builtin_prefetch(inner + outer[queue[k + 8]]);
    for (int q = outer[queue[k]]; q < outer[queue[k] + 1]; ++q) {
      const auto c = static_cast<std::uint32_t>(inner[q]);
      if (!reached[c]) {
        reached[c] = 1;
        queue[tail++] = c;
      }
    }
  }
  if (tail == rows) return;
  double* value = a_.valuePtr();
  for (std::size_t r = 0; r < rows; ++r)
    if (!reached[r]) {
      for (int q = outer[r]; q < outer[r + 1]; ++q)
        value[q] = static_cast<std::size_t>(inner[q]) == r ? 1.0 : 0.0;
      b_[static_cast<Eigen::Index>(r)] = 0.0;
      solution_[static_cast<Eigen::Index>(r)] = 0.0;
      const std::uint32_t i = rowParticle_[r];
      role_[i] = Role::Excluded;
      p_[i] = 0.0;
      ++report.isolatedParticles;
    }
}

template <int Dim>
void MpsSimulation<Dim>::assemble(double dt) {
  // -Lap P + (rho0 alpha / dt^2) P = -source, rows for the unknowns (fluid and wall, not surface).
  PhaseTimer timer(times_, PhaseTimes::Assembly);
  const std::size_t n = x_.size();
  rowParticle_.clear();
  row_.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (role_[i] == Role::Unknown) {
      row_[i] = static_cast<int>(rowParticle_.size());
      rowParticle_.push_back(static_cast<std::uint32_t>(i));
    }
  const std::size_t rows = rowParticle_.size();
  const double c = 2.0 * Dim / (k_.lambda * k_.n0Laplacian);
  const double diagonalShift = scene_.rho0 * scene_.compressibility / (dt * dt);

  std::vector<int> outer(rows + 1, 0);
  parallelFor(rows, [&](std::size_t r) {
    const std::size_t i = rowParticle_[r];
    int count = 1;
    for (const auto& q : laplacianPairs(i)) count += row_[q.j] >= 0;
    outer[r + 1] = count;
  });
  for (std::size_t r = 0; r < rows; ++r) outer[r + 1] += outer[r];

  a_.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(rows));
  // Room to grow: Eigen reallocates to the exact size (and the pages are fresh) whenever it grows, which
  // in a filling flow is every step.
  a_.data().resize(outer[rows], 0.25);
  a_.resizeNonZeros(outer[rows]);
  std::copy(outer.begin(), outer.end(), a_.outerIndexPtr());
  int* inner = a_.innerIndexPtr();
  double* value = a_.valuePtr();
  const bool mirrored = mirroredWalls();
  const bool walls = !walls_.empty();
  b_.resize(static_cast<Eigen::Index>(rows));
  touchesDirichlet_.resize(rows);
  solution_.resize(static_cast<Eigen::Index>(rows));
  parallelFor(rows, [&](std::size_t r) {
    const std::size_t i = rowParticle_[r];
    int q = outer[r];
    int diagonalAt = -1;
    double diagonal = diagonalShift;
    bool dirichlet = false;
    // Pairs come in increasing index order (cell order), so columns stay sorted.
    double known = 0.0;  // mirrored walls' terms, moved to the right-hand side
    for (const auto& pair : laplacianPairs(i)) {
      const std::uint32_t j = pair.j;
      const double w = pair.w;
      if (mirrored && type_[j] != ParticleType::Fluid) {
        // P_j - P_i = rho0 g.r_ij where that leaves P_j >= 0 (at the previous step's P_i); above the
        // water, where it would not, the wall sees the air: P_j = 0, a Dirichlet neighbour.
        const double hydrostatic = hydrostaticDifference(xStar_[j] - xStar_[i]);
        if (p_[i] + hydrostatic >= 0.0) {
          known += c * w * hydrostatic;
        } else {
          diagonal += c * w;
          dirichlet = true;
        }
        continue;
      }
      if (role_[j] == Role::Excluded) continue;
      diagonal += c * w;
      if (row_[j] < 0) {  // Dirichlet neighbour: P = 0
        dirichlet = true;
        continue;
      }
      if (diagonalAt < 0 && static_cast<std::size_t>(row_[j]) > r) diagonalAt = q++;
      inner[q] = row_[j];
      value[q++] = -c * w;
    }
    // A distance wall: its wet virtual particles' P_j - P_i = rho0 g.r_ij, known (mirrored walls' Neumann);
    // its dry ones (above the water, at the previous step's P_i) see the air: P_j = 0, Dirichlet.
    if (walls && wallNear_[i]) {
      const WallTerms<Dim>& wall = wallTerms_[i];
      const double wet = wetShare(i, wall);
      known += wet * c * hydrostaticDifference(wall.laplacianR);
      if (wet < 1.0) {
        diagonal += (1.0 - wet) * c * wall.laplacianWeight;
        dirichlet = true;
      }
    }
    if (diagonalAt < 0) diagonalAt = q++;
    inner[diagonalAt] = static_cast<int>(r);
    value[diagonalAt] = diagonal;
    touchesDirichlet_[r] = dirichlet;
    b_[static_cast<Eigen::Index>(r)] = -source_[i] + known;
    solution_[static_cast<Eigen::Index>(r)] = p_[i];  // warm start from the previous pressure
  });
}

template <int Dim>
void MpsSimulation<Dim>::solve(StepReport& report) {
  PhaseTimer timer(times_, PhaseTimes::Solve);
  report.unknowns = rowParticle_.size() - report.isolatedParticles;  // isolated rows are the identity
  if (report.unknowns > 0) {
    const SolveReport s = solver_->solve(a_, b_, solution_);
    times_.solveSetupSeconds += s.setupSeconds;
    report.solverIterations = s.iterations;
    report.solverResidual = s.residual;
    if (!s.converged) {
      std::ostringstream detail;
      detail << solver_->name() << " did not converge: relative residual " << s.residual << " after "
             << s.iterations << " iterations (tolerance " << scene_.tolerance << ", " << report.unknowns
             << " unknowns); try a smaller time step";
      fail(kNone, "pressure", detail.str());
    }
  }
  const bool clamp = scene_.negativePressure == NegativePressure::Clamp;
  auto solved = [&](std::size_t i) { return row_[i] >= 0 ? solution_[row_[i]] : 0.0; };
  const std::size_t bad = firstWhere(x_.size(), [&](std::size_t i) { return !std::isfinite(solved(i)); });
  if (bad < x_.size()) fail(bad, "pressure", "not finite after the solve");
  parallelFor(x_.size(), [&](std::size_t i) { p_[i] = clamp ? std::max(solved(i), 0.0) : solved(i); });
}

template <int Dim>
void MpsSimulation<Dim>::correct(double dt) {
  // V[n+1] = V* - (dt/rho0) grad P with the minimum-pressure gradient; U[n+1] = U* + dt (V[n+1] - V*).
  PhaseTimer timer(times_, PhaseTimes::Correction);
  const double scale = dt / scene_.rho0;
  const bool walls = !walls_.empty();
  dv_.assign(x_.size(), Vec::Zero());
  parallelFor(x_.size(), [&](std::size_t i) {
    if (type_[i] != ParticleType::Fluid || driven_[i]) {
      x_[i] = xStar_[i];
      v_[i] = vStar_[i];
      return;
    }
    const PairRange<Dim> nb = pairs(i);
    if (mirroredWalls())
      dv_[i] = -scale * pressureGradient(i, nb, kAllTypes, [&](const PairRef<Dim>& q) {
        return type_[q.j] != ParticleType::Fluid ? mirroredPressure(i, q) : p_[q.j];
      });
    else
      dv_[i] = -scale * pressureGradient(i, nb, kPressureTypes, Ops::phiAt(p_),
                                         walls && wallNear_[i] ? &wallTerms_[i] : nullptr);
  });
  if (scene_.densityEstimate == DensityEstimate::Deformation) {
    // Carry the density through the correction: Rho[n+1] = Rho* / det(I + dt grad V'), V' = V[n+1] - V*.
    parallelFor(x_.size(), [&](std::size_t i) {
      if (type_[i] != ParticleType::Fluid) return;
      if (surface_[i]) {  // P = 0 holds the free surface at rest density; one-sided gradients would drift
        rho_[i] = scene_.rho0;
        return;
      }
      Mat g = Ops::velocityGradient(i, type_, dv_, pairs(i), k_.n0Gradient, kPressureTypes);
      if (walls && wallNear_[i]) g -= (Dim / k_.n0Gradient) * dv_[i] * wallTerms_[i].gradient.transpose();
      rho_[i] = rhoStar_[i] / (Mat::Identity() + dt * g).determinant();
    });
  }
  parallelFor(x_.size(), [&](std::size_t i) {
    if (type_[i] != ParticleType::Fluid || driven_[i]) return;
    v_[i] = vStar_[i] + dv_[i];
    x_[i] = xStar_[i] + dt * dv_[i];
    if (!solidBoxes_.clear(x_[i]) || !solidField_.empty()) keepOutOfSolids(i);
  });
}

template <int Dim>
void MpsSimulation<Dim>::checkState() const {
  auto inside = [&](std::size_t i) {
    return (x_[i].array() >= domainMin_.array()).all() && (x_[i].array() <= domainMax_.array()).all();
  };
  // The first failing fluid particle (found in parallel, the smallest index), reported.
  const std::size_t i = firstWhere(x_.size(), [&](std::size_t k) {
    return type_[k] == ParticleType::Fluid && !(x_[k].allFinite() && v_[k].allFinite() && inside(k));
  });
  if (i == x_.size()) return;
  if (!x_[i].allFinite()) fail(i, "position", "not finite (the step blew up)");
  if (!v_[i].allFinite()) fail(i, "velocity", "not finite (the step blew up)");
  failLeftDomain(i, "", x_[i], v_[i].norm());
}

template <int Dim>
void MpsSimulation<Dim>::checkMoved(const char* stage) const {
  const std::size_t i = firstWhere(xStar_.size(), [&](std::size_t k) {
    return type_[k] == ParticleType::Fluid && !(xStar_[k].allFinite() && grid_->contains(xStar_[k]));
  });
  if (i == xStar_.size()) return;
  if (!xStar_[i].allFinite())
    fail(i, "position", std::string("not finite after the ") + stage + " (the step blew up)");
  failLeftDomain(i, std::string(" in the ") + stage + ",", xStar_[i], vStar_[i].norm());
}

template <int Dim>
void MpsSimulation<Dim>::failLeftDomain(std::size_t i, const std::string& when, const Vec& x,
                                        double speed) const {
  std::ostringstream s;
  s << "left the domain" << when << " at " << x.transpose() << " (domain " << domainMin_.transpose() << " to "
    << domainMax_.transpose() << "); speed " << speed << " m/s";
  fail(i, "position", s.str());
}

template <int Dim>
void MpsSimulation<Dim>::relistAfterCollisions(double dt, bool skinShort, StepReport& report) {
  // The lists hold the pairs within listRadius_ at U* before the collisions, which moved each particle by
  // dt |dv|: a pair's distance changed by at most the sum of its two moves, so every pair now within
  // reMax_ is still listed unless that sum passes the skin. Particles that moved more than half the skin
  // ("movers") are listed again, and so is every particle now within the list radius of one (it may lack
  // the mover). Without viscosity the skin is short (kLocalSkin): few particles move that far in their
  // collisions, and shorter lists make the pair phases cheaper (the knee-deep room at Courant 0.5: a skin
  // of 0.1 l0 instead of the 0.44 l0 that its worst collision set when all lists were made again, 39
  // candidates a particle instead of 61). With viscosity the lists also serve the next step's viscous
  // term when particles moved little (listForViscosity), so the skin follows how far they move.
  const std::size_t n = x_.size();
  const double skin = listRadius_ - reMax_;
  const double threshold2 = std::pow(0.5 * skin / dt, 2);
  movers_.clear();
  double fastest2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dv2 = dv_[i].squaredNorm();
    fastest2 = std::max(fastest2, dv2);
    if (dv2 > threshold2) movers_.push_back(static_cast<std::uint32_t>(i));
  }
  const bool viscous = scene_.nu > 0;
  if (!movers_.empty()) {
    PhaseTimer timer(times_, PhaseTimes::Neighbours);
    const double moved = dt * std::sqrt(fastest2);
    if (viscous || movers_.size() > n / 16) {
      // All lists, the skin widened to the furthest move, in the sort's bins (still in cell order): with
      // viscosity (see above), or when so many moved that a repair, which also lists each mover's
      // neighbours, would list most particles anyway.
      listRadius_ = reMax_ + 2.0 * moved + 0.01 * l0_;
      grid_->relist(xStar_, type_, listCentres(), listRadius_, nb_, maskOf(ParticleType::Wall), moved);
      if (viscous) listPositions_ = xStar_;
      report.neighbourListRebuilt = skinShort = true;
      report.relisted = n;
    } else {
      report.relisted = grid_->repair(xStar_, type_, listCentres(), listRadius_, nb_, moved, movers_);
    }
  }
  // The skin widens after a step that had to list all again (splashing flows move particles further in
  // their collisions) and narrows slowly while none has to.
  if (viscous)
    predictedSkin_ = skinShort ? std::min(0.5, 1.5 * predictedSkin_) : std::max(0.05, 0.98 * predictedSkin_);
  else
    predictedSkin_ = kLocalSkin;
}

template <int Dim>
StepReport MpsSimulation<Dim>::step(double limit) {
  StepReport report;
  applyOpenBoundaries(report);
  double dt = chooseTimeStep();
  if (limit < std::numeric_limits<double>::infinity())
    dt = limit / std::max(1.0, std::ceil(limit / dt - 1e-6));
  markDriven();
  try {
    // A rebuild for the viscosity because of long moves says the skin is short, as one after the collisions.
    const bool skinShort = scene_.nu > 0 && listForViscosity(report.emitted > 0 || report.removed > 0);
    predict(dt, report.emitted == 0 && report.removed == 0);
    checkMoved("prediction");
    sortAndListNeighbours();
    collide(dt);
    checkMoved("collisions");
    relistAfterCollisions(dt, skinShort, report);
  } catch (const NeighbourListOverflow& e) {  // the state is as the last step left it
    fail(kNone, "neighbour lists", e.what());
  }
  computeSourceAndSurface(dt);
  assemble(dt);
  if (scene_.compressibility == 0.0) excludeClustersWithoutDirichlet(report);
  solve(report);
  correct(dt);
  checkState();
  for (std::size_t k = 0; k < scene_.inflows.size(); ++k)
    if (inflowActive(scene_.inflows[k])) inflowTravel_[k] += scene_.inflows[k].velocity.norm() * dt;
  time_ += dt;
  ++step_;
  report.step = step_;
  report.time = time_;
  report.dt = dt;
  for (std::size_t i = 0; i < x_.size(); ++i) report.surfaceParticles += surface_[i];
  return report;
}

template <int Dim>
Snapshot MpsSimulation<Dim>::snapshotHeader() const {
  Snapshot s;
  s.dimension = Dim;
  s.time = time_;
  s.step = step_;
  s.l0 = l0_;
  return s;
}

template <int Dim>
std::vector<std::uint32_t> MpsSimulation<Dim>::inIdOrder(bool fluidOnly) const {
  // Particle-id order (ids grow as inflows add particles; outflows leave gaps): placed by id, not
  // sorted (a sort of the knee-deep room's 28,000 particles took 2 ms a snapshot, 30 snapshots a second).
  std::vector<std::uint32_t> slot(nextId_, kNoSlot);
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (!fluidOnly || type_[i] == ParticleType::Fluid) slot[id_[i]] = static_cast<std::uint32_t>(i);
  std::vector<std::uint32_t> byId;
  byId.reserve(x_.size());
  for (std::uint32_t i : slot)
    if (i != kNoSlot) byId.push_back(i);
  return byId;
}

template <int Dim>
Snapshot MpsSimulation<Dim>::snapshot() const {
  Snapshot s = snapshotHeader();
  const std::size_t n = x_.size();
  s.positions.assign(n, Eigen::Vector3f::Zero());
  s.velocities.assign(n, Eigen::Vector3f::Zero());
  s.types.resize(n);
  auto& pressureField = s.fields["pressure"];
  auto& density = s.fields["number_density"];
  auto& surface = s.fields["surface"];
  pressureField.resize(n);
  density.resize(n);
  surface.resize(n);
  const std::vector<double> pressure = pressureForOutput();
  const std::vector<std::uint32_t> byId = inIdOrder(false);
  parallelFor(n, [&](std::size_t k) {
    const std::size_t i = byId[k];
    s.positions[k].head<Dim>() = x_[i].template cast<float>();
    s.velocities[k].head<Dim>() = v_[i].template cast<float>();
    s.types[k] = type_[i];
    pressureField[k] = static_cast<float>(pressure[i]);
    density[k] = static_cast<float>(n_[i] / k_.n0Gradient);
    surface[k] = surface_[i];
  });
  return s;
}

template <int Dim>
Snapshot MpsSimulation<Dim>::fluidSnapshot() const {
  Snapshot s = snapshotHeader();
  const std::vector<std::uint32_t> byId = inIdOrder(true);
  const std::size_t n = byId.size();
  s.positions.assign(n, Eigen::Vector3f::Zero());
  s.velocities.assign(n, Eigen::Vector3f::Zero());
  s.types.assign(n, ParticleType::Fluid);
  parallelFor(n, [&](std::size_t k) {
    s.positions[k].head<Dim>() = x_[byId[k]].template cast<float>();
    s.velocities[k].head<Dim>() = v_[byId[k]].template cast<float>();
  });
  return s;
}

template <int Dim>
std::vector<double> MpsSimulation<Dim>::pressureForOutput() const {
  std::vector<double> p = p_;  // 0 at mirrored walls, which are never unknowns
  // Mirrored walls have no pressure of their own: show the mean of what their fluid neighbours gave them
  // in the last step, weighted by w (Adami et al. 2012's wall pressure), from the last step's pairs.
  if (!mirroredWalls() || pairCount_.size() != x_.size()) return p;
  // Summed over a fixed number of particle ranges in parallel, each into its own arrays, then range by
  // range: the same bits for any thread count.
  const std::size_t n = x_.size(), ranges = 4;
  std::vector<double> sum(ranges * n, 0.0), weight(ranges * n, 0.0);
  tbb::parallel_for(std::size_t{0}, ranges, [&](std::size_t c) {
    double* sumOf = sum.data() + c * n;
    double* weightOf = weight.data() + c * n;
    for (std::size_t i = c * n / ranges; i < (c + 1) * n / ranges; ++i) {
      if (type_[i] != ParticleType::Fluid) continue;
      for (const auto& q : pairs(i))
        if (type_[q.j] != ParticleType::Fluid) {
          sumOf[q.j] += q.wGradient * mirroredPressure(i, q);
          weightOf[q.j] += q.wGradient;
        }
    }
  });
  parallelFor(n, [&](std::size_t j) {
    double total = 0.0, w = 0.0;
    for (std::size_t c = 0; c < ranges; ++c) {
      total += sum[c * n + j];
      w += weight[c * n + j];
    }
    if (w > 0.0) p[j] += total / w;
  });
  return p;
}

template <int Dim>
Diagnostics MpsSimulation<Dim>::diagnostics() const {
  Diagnostics d;
  d.time = time_;
  d.frontX = -std::numeric_limits<double>::infinity();
  const double cell = std::pow(l0_, Dim);
  const double mass = scene_.rho0 * cell;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (type_[i] != ParticleType::Fluid) continue;
    ++d.fluidParticles;
    // Compression shrinks a particle's volume; a thin neighbourhood (free surface) does not grow it.
    d.volume += cell * k_.n0Gradient / std::max(n_[i], k_.n0Gradient);
    const double v2 = v_[i].squaredNorm();
    d.kineticEnergy += 0.5 * mass * v2;
    d.maxSpeed = std::max(d.maxSpeed, std::sqrt(v2));
    d.frontX = std::max(d.frontX, x_[i][0]);
  }
  return d;
}

}  // namespace

std::unique_ptr<Simulation> Simulation::create(const Scene& scene, const std::vector<SolidShape>& solids) {
  if (scene.dimension == 2) return std::make_unique<MpsSimulation<2>>(scene, solids);
  if (scene.dimension == 3) return std::make_unique<MpsSimulation<3>>(scene, solids);
  throw std::invalid_argument("Simulation::create: dimension must be 2 or 3");
}

}  // namespace mpscave::sim
