#pragma once
// How the solids act on the water (docs/method-as-implemented.md, Walls): one interface, and the two
// boundary models behind it, each in a class of its own (as SPlisHSPlasH keeps its boundary models):
//   ParticleWalls   the solids are wall and dummy particles in the simulation's own arrays, neighbours of
//                   the fluid like any other particle; the wall particles' pressure is solved (a row each)
//                   or mirrored from the fluid particle that sees them (P_i + rho0 g.r, no row).
//   DistanceWallModel  the solids are their signed distance; a fluid particle's operators get the solids'
//                   share as functions of where it is (DistanceWalls.hpp), with no solid particle.
// The simulation asks its model at every place where the solids enter a step: which particles the scene
// starts with, the solids' terms at a fluid particle (number density, centroid, divergence, corrective
// matrix), their share of its pressure row, of its pressure gradient and of its viscous term, and the
// collision with their surface. Both models take the same Neumann condition at the wall: a solid's virtual
// or wall particle j has the pressure P_i + rho0 g.r_ij of the fluid particle i that sees it, and the air's
// (zero) where that would be negative, above the water.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "DistanceWalls.hpp"
#include "mpscave/sim/Scene.hpp"

namespace mpscave::sim::detail {

template <int Dim>
class Boundary {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;

  Boundary(double rho0, const Vec& gravity, double l0, double reGradient)
      : rho0_(rho0), gravity_(gravity), l0_(l0), reGrad_(reGradient) {}
  virtual ~Boundary() = default;
  Boundary(const Boundary&) = delete;
  Boundary& operator=(const Boundary&) = delete;

  /// The solids are particles of the simulation's arrays (wall and dummy), generated with the fluid.
  virtual bool solidParticles() const = 0;
  /// Wall particles take no row: their pressure is mirrored from each fluid particle that sees them.
  virtual bool mirrored() const = 0;
  /// Once the particles are generated, for a scene with solids: the lattice they stand on, through
  /// `lattice`, and the domain [lo, hi] (distance walls build their map there).
  virtual void prepare(const Vec& lo, const Vec& hi, const Vec& lattice) = 0;
  /// The model adds terms of its own to fluid particles' operators (termsAt and the shares below).
  virtual bool hasTerms() const = 0;
  /// The solids' terms at a fluid particle at x (near = false beyond every radius, and always for
  /// particle walls, whose particles are neighbours instead).
  virtual WallTerms<Dim> termsAt(const Vec& x) const = 0;
  /// The terms' share of fluid particle i's pressure row (Laplacian coefficient c, i's previous pressure
  /// pI): the right-hand side's known part, the diagonal, and whether it touches a Dirichlet value.
  virtual void addToRow(double pI, const WallTerms<Dim>& wall, double c, double& known, double& diagonal,
                        bool& dirichlet) const = 0;
  /// The smallest pressure the terms' virtual particles have (the minimum-pressure gradient's reference).
  virtual double minimumPressure(double pI, const WallTerms<Dim>& wall) const = 0;
  /// The terms' share of sum (P_j - P_min) w r / |r|^2 (before the factor Dim / n0).
  virtual Vec gradientSum(double pI, double pMin, const WallTerms<Dim>& wall) const = 0;
  /// v_j - v_i of the terms' virtual particles for a fluid particle moving at v, were the solids at rest:
  /// the viscous Laplacian's share is nu (2 Dim / (lambda n0)) (laplacianWeight times it plus
  /// movingViscousSum).
  virtual Vec velocityDifference(const Vec& v, const WallTerms<Dim>& wall) const = 0;
  /// The moving solids' part of that sum: sum w v_j of their virtual particles (no-slip), or its normal
  /// part twice (free-slip), m/s.
  virtual Vec movingViscousSum(const WallTerms<Dim>& wall) const = 0;
  /// Moves the kinematic bodies to time t (s): their centres and velocities for what follows.
  virtual void setTime(double t) = 0;
  /// Floating bodies: where this step of dt (s) has them at their velocity, for the step's operators.
  virtual void moveFloating(double dt) = 0;
  /// Floating bodies: their velocity from the water's force on each (forces[k], N or N/m, for every
  /// body) and gravity over dt, and their position at the step's end from it.
  virtual void pushFloating(const std::vector<Vec>& forces, double dt) = 0;
  /// Body k's centre and velocity now, m and m/s (0 for particle walls, which have none).
  virtual Vec bodyCentre(std::size_t k) const = 0;
  virtual Vec bodyVelocity(std::size_t k) const = 0;
  /// The fastest solid's speed at the time set, m/s (the time step's Courant condition).
  virtual double fastestSolid() const = 0;
  /// A fluid particle found inside a moving solid or closer to it than `margin` (m) is put back on the
  /// margin, and loses its velocity into it relative to it (restitution e).
  virtual void keepOutOfMovingSolids(Vec& x, Vec& v, double margin, double e) const = 0;
  /// The velocity change of a fluid particle at x moving at v (after the collisions with particles, dv)
  /// from a collision with the solids' surface, restitution e; zero where it does not touch them.
  virtual Vec collision(const Vec& x, const Vec& v, double e) const = 0;

  /// rho0 g.r: the hydrostatic pressure difference over r (m), Pa.
  double hydrostaticDifference(const Vec& r) const { return rho0_ * gravity_.dot(r); }
  /// A wall particle r from fluid particle i at pressure pI, as i sees it: the Neumann condition's
  /// P_i + rho0 g.r, and zero (the air's) where that would be negative: above the water, the extrapolation
  /// would give the dry walls a suction that draws the water up along them.
  double mirroredPressure(double pI, const Vec& r) const {
    return std::max(0.0, pI + hydrostaticDifference(r));
  }

 protected:
  double rho0_;
  Vec gravity_;
  double l0_, reGrad_;
};

/// Wall and dummy particles: everything they give the fluid comes through the pairs.
template <int Dim>
class ParticleWalls final : public Boundary<Dim> {
 public:
  using typename Boundary<Dim>::Vec;
  ParticleWalls(WallPressure pressure, double rho0, const Vec& gravity, double l0, double reGradient)
      : Boundary<Dim>(rho0, gravity, l0, reGradient), mirrored_(pressure == WallPressure::Mirrored) {}
  bool solidParticles() const override { return true; }
  bool mirrored() const override { return mirrored_; }
  void prepare(const Vec&, const Vec&, const Vec&) override {}
  bool hasTerms() const override { return false; }
  WallTerms<Dim> termsAt(const Vec&) const override { return {}; }
  void addToRow(double, const WallTerms<Dim>&, double, double&, double&, bool&) const override {}
  double minimumPressure(double pI, const WallTerms<Dim>&) const override { return pI; }
  Vec gradientSum(double, double, const WallTerms<Dim>&) const override { return Vec::Zero(); }
  Vec velocityDifference(const Vec&, const WallTerms<Dim>&) const override { return Vec::Zero(); }
  Vec movingViscousSum(const WallTerms<Dim>&) const override { return Vec::Zero(); }
  void setTime(double) override {}
  void moveFloating(double) override {}
  void pushFloating(const std::vector<Vec>&, double) override {}
  Vec bodyCentre(std::size_t) const override { return Vec::Zero(); }
  Vec bodyVelocity(std::size_t) const override { return Vec::Zero(); }
  double fastestSolid() const override { return 0.0; }
  void keepOutOfMovingSolids(Vec&, Vec&, double, double) const override {}
  Vec collision(const Vec&, const Vec&, double) const override { return Vec::Zero(); }

 private:
  bool mirrored_;
};

/// Solids as signed distance fields (DistanceWalls.hpp): the terms of the virtual particles a particle wall
/// would have, with the mirrored walls' Neumann pressure, no-slip or free-slip viscosity, and a collision
/// with the surface. Kinematic bodies (Scene::bodies) each have a map of their own, in their frame, moved
/// with them: a fluid particle's terms are the static solids' and every body's within reach, summed (where
/// a body touches a static solid, both count: the overlap's share is counted twice), with the bodies'
/// velocities in the viscous and divergence terms and the collision.
template <int Dim>
class DistanceWallModel final : public Boundary<Dim> {
 public:
  using typename Boundary<Dim>::Vec;
  using Distance = typename DistanceWalls<Dim>::Distance;

  /// `distance`: the static solids' signed distance and outward normal at x, the normal only where the
  /// distance is below the third argument; `staticSolids`: the scene has any (tank, obstacles, meshes).
  /// The maps are built by prepare(), once the particles' lattice is known.
  DistanceWallModel(std::function<double(const Vec&, Vec&, double)> distance, bool staticSolids,
                    const std::vector<Body>& bodies, WallSlip slip, double rho0, const Vec& gravity,
                    double l0, double reGradient, double reLaplacian)
      : Boundary<Dim>(rho0, gravity, l0, reGradient),
        distance_(std::move(distance)),
        staticSolids_(staticSolids),
        slip_(slip),
        reLap_(reLaplacian) {
    for (const Body& b : bodies) {
      MovingBody m{b, {}, Vec::Zero(), Vec::Zero(), Vec::Zero(), b.density * b.volume(Dim)};
      if (b.floating()) {
        m.centre = m.start = b.path.front().position.template head<Dim>();
        m.velocity = b.velocity.template head<Dim>();
      }
      bodies_.push_back(m);
    }
  }

  /// The static solids' map over [lo, hi], its nodes on the lattice through `lattice`. The meshes' normal
  /// (six samples of their field) only where the map can use it: within the largest radius and a node
  /// cell's diagonal. Each body's map about its centre, its nodes l0/2 off a box's faces.
  void prepare(const Vec& lo, const Vec& hi, const Vec& lattice) override {
    const double within = std::max(this->reGrad_, reLap_) + 2.0 * this->l0_;
    if (staticSolids_)
      walls_ = DistanceWalls<Dim>([this, within](const Vec& x, Vec& n) { return distance_(x, n, within); },
                                  lo, hi, lattice, this->l0_, this->reGrad_, reLap_);
    for (MovingBody& m : bodies_) {
      const Vec half = m.body.halfExtent(Dim).template head<Dim>();
      const Body* body = &m.body;
      m.map = DistanceWalls<Dim>([this, body](const Vec& x, Vec& n) { return bodyDistance(*body, x, n); },
                                 -half, half, Vec(half + Vec::Constant(0.5 * this->l0_)), this->l0_,
                                 this->reGrad_, reLap_);
    }
  }

  bool solidParticles() const override { return false; }
  bool mirrored() const override { return false; }
  bool hasTerms() const override { return !walls_.empty() || !bodies_.empty(); }
  WallTerms<Dim> termsAt(const Vec& x) const override {
    WallTerms<Dim> t = walls_.empty() ? WallTerms<Dim>{} : walls_.at(x);
    for (const MovingBody& m : bodies_) {
      if (beyond(m, x, reMax())) continue;
      const WallTerms<Dim> b = m.map.at(Vec(x - m.centre));
      if (!b.near) continue;
      if (!t.near || b.distance < t.distance) {
        t.normal = b.normal;
        t.distance = b.distance;
      }
      t.near = true;
      t.moving = true;
      t.numberDensity += b.numberDensity;
      t.count += b.count;
      t.sumR += b.sumR;
      t.gradient += b.gradient;
      t.moment += b.moment;
      t.laplacianWeight += b.laplacianWeight;
      t.laplacianR += b.laplacianR;
      t.laplacianVelocity += b.laplacianWeight * m.velocity;
      t.gradientVelocity += m.velocity.dot(b.gradient);
    }
    return t;
  }

  /// The wet virtual particles' P_j - P_i = rho0 g.r_ij, known (mirrored walls' Neumann); the dry ones
  /// (above the water, at the previous step's P_i) see the air: P_j = 0, Dirichlet.
  void addToRow(double pI, const WallTerms<Dim>& wall, double c, double& known, double& diagonal,
                bool& dirichlet) const override {
    const double wet = wetShare(pI, wall);
    known += wet * c * this->hydrostaticDifference(wall.laplacianR);
    if (wet < 1.0) {
      diagonal += (1.0 - wet) * c * wall.laplacianWeight;
      dirichlet = true;
    }
  }

  /// The smallest mirrored pressure among the virtual particles within the gradient radius,
  /// max(0, P_i - rho0 g h) with h the height above particle i of the highest of them (a flat wall's
  /// particles l0/2 and more behind its surface): the reference takes it as it takes a mirrored wall
  /// particle's.
  double minimumPressure(double pI, const WallTerms<Dim>& wall) const override {
    const double g = this->gravity_.norm();
    if (g == 0.0) return pI;
    const double c = -wall.normal.dot(this->gravity_) / g;  // n.up
    const double behind = wall.distance + 0.5 * this->l0_;
    const double reG = this->reGrad_;
    const double height = c * reG <= -behind
                              ? reG
                              : -behind * c + std::sqrt(std::max(0.0, 1.0 - c * c)) *
                                                  std::sqrt(std::max(0.0, reG * reG - behind * behind));
    return std::max(0.0, pI - this->rho0_ * g * height);
  }

  /// sum over the wall of (P_i + rho0 g.r - P_min) w r / |r|^2, the hydrostatic part for the wet share.
  Vec gradientSum(double pI, double pMin, const WallTerms<Dim>& wall) const override {
    return (pI - pMin) * wall.gradient + wetShare(pI, wall) * this->rho0_ * (wall.moment * this->gravity_);
  }

  /// The virtual particles at rest (no-slip), or moving at the particle's velocity with its normal part
  /// reversed (free-slip).
  Vec velocityDifference(const Vec& v, const WallTerms<Dim>& wall) const override {
    return slip_ == WallSlip::NoSlip ? Vec(-v) : Vec(-2.0 * v.dot(wall.normal) * wall.normal);
  }
  Vec movingViscousSum(const WallTerms<Dim>& wall) const override {
    if (slip_ == WallSlip::NoSlip) return wall.laplacianVelocity;
    return 2.0 * wall.laplacianVelocity.dot(wall.normal) * wall.normal;
  }

  void setTime(double t) override {
    for (MovingBody& m : bodies_) {
      if (m.body.floating()) continue;
      m.centre = m.body.centreAt(t).template head<Dim>();
      m.velocity = m.body.velocityAt(t).template head<Dim>();
    }
  }
  void moveFloating(double dt) override {
    for (MovingBody& m : bodies_)
      if (m.body.floating()) {
        m.start = m.centre;
        m.centre = m.start + dt * m.velocity;
      }
  }
  /// Semi-implicit Euler: v += dt (F / m + g), then x = x_start + dt v; then the contact with the static
  /// solids (keepOffStaticSolids).
  void pushFloating(const std::vector<Vec>& forces, double dt) override {
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
      MovingBody& m = bodies_[k];
      if (!m.body.floating()) continue;
      m.velocity += dt * (forces[k] / m.mass + this->gravity_);
      m.centre = m.start + dt * m.velocity;
      keepOffStaticSolids(m);
    }
  }
  Vec bodyCentre(std::size_t k) const override { return bodies_[k].centre; }
  Vec bodyVelocity(std::size_t k) const override { return bodies_[k].velocity; }
  double fastestSolid() const override {
    double v = 0.0;
    for (const MovingBody& m : bodies_) v = std::max(v, m.velocity.norm());
    return v;
  }

  /// A fluid particle closer to a solid than kCollision l0 and approaching it (relative to it, for a body)
  /// loses its approaching velocity with restitution e, as against a wall particle. A surface particle
  /// (P = 0) feels no pressure from the wall and would drift into it, and into a corner, where it enters
  /// the system with the walls' number density (the 2D dam break at l0 = 0.003: a particle 0.1 l0 from
  /// both walls of the far corner took 179 kPa and the run blew up).
  Vec collision(const Vec& x, const Vec& v, double e) const override {
    Vec normal;
    const double reach = kCollision * this->l0_;
    Vec dv = Vec::Zero();
    if (distance_(x, normal, reach) < reach) {
      const double into = v.dot(normal);
      if (into < 0.0) dv = -(1.0 + e) * into * normal;
    }
    for (const MovingBody& m : bodies_) {
      if (beyond(m, x, reach) || !(bodyDistance(m.body, Vec(x - m.centre), normal) < reach)) continue;
      const double into = (v + dv - m.velocity).dot(normal);
      if (into < 0.0) dv -= (1.0 + e) * into * normal;
    }
    return dv;
  }

  void keepOutOfMovingSolids(Vec& x, Vec& v, double margin, double e) const override {
    for (const MovingBody& m : bodies_) {
      if (beyond(m, x, margin)) continue;
      Vec normal;
      const double past = margin - bodyDistance(m.body, Vec(x - m.centre), normal);
      if (!(past > 0.0) || normal.isZero()) continue;
      x += past * normal;
      const double into = (v - m.velocity).dot(normal);
      if (into < 0.0) v -= (1.0 + e) * into * normal;
    }
  }

  /// The bodies, their centres and velocities at the time set.
  struct MovingBody {
    Body body;
    DistanceWalls<Dim> map;
    Vec centre, velocity;
    Vec start;    ///< floating: the centre at the step's start
    double mass;  ///< floating: kg (kg/m in 2D)
    std::vector<Vec> probes = {};  ///< floating: points of its surface about its centre (contacts)
  };
  const std::vector<MovingBody>& bodies() const { return bodies_; }
  /// Body k's own terms at x (none beyond its reach).
  WallTerms<Dim> bodyTermsAt(std::size_t k, const Vec& x) const {
    if (beyond(bodies_[k], x, reMax())) return {};
    return bodies_[k].map.at(Vec(x - bodies_[k].centre));
  }

  /// Points on a body's surface about its centre: a box's corners, edge middles and face centres; a sphere's
  /// or capsule's points in 16 (2D) or 26 (3D) directions from its centre or its segment's ends.
  static std::vector<Vec> surfaceProbes(const Body& b) {
    std::vector<Vec> probes, directions;
    int k[3] = {0, 0, 0};
    for (k[2] = Dim == 3 ? -1 : 0; k[2] <= (Dim == 3 ? 1 : 0); ++k[2])
      for (k[1] = -1; k[1] <= 1; ++k[1])
        for (k[0] = -1; k[0] <= 1; ++k[0]) {
          Vec d;
          for (int a = 0; a < Dim; ++a) d[a] = k[a];
          if (!d.isZero()) directions.push_back(d);
        }
    if (Dim == 2)  // and the eight between
      for (int j = 0; j < 8; ++j) {
        const double a = (j + 0.5) * 3.14159265358979 / 4.0;
        Vec d = Vec::Zero();
        d[0] = std::cos(a);
        d[1] = std::sin(a);
        directions.push_back(d);
      }
    if (b.shape == BodyShape::Box) {
      const Vec half = (0.5 * b.size).template head<Dim>();
      for (const Vec& d : directions)
        if (d.cwiseAbs().maxCoeff() == 1.0 && (d.array() == d.array().round()).all())
          probes.push_back(Vec(d.cwiseProduct(half)));
      return probes;
    }
    const double half = b.shape == BodyShape::Capsule ? 0.5 * b.length : 0.0;
    for (const Vec& d : directions) {
      Vec p = b.radius * d.normalized();
      p[Dim - 1] += d[Dim - 1] > 0 ? half : d[Dim - 1] < 0 ? -half : 0.0;
      probes.push_back(p);
      if (half > 0.0 && d[Dim - 1] == 0.0) {  // the cylinder's ends, on both sides
        Vec q = p;
        q[Dim - 1] = half;
        probes.push_back(q);
        q[Dim - 1] = -half;
        probes.push_back(q);
      }
    }
    return probes;
  }

  /// The collision's distance from the solids, in l0 (a tenth: at a quarter, the still-water tests' free
  /// surface moved 0.55 % of H instead of 0.33 %).
  static constexpr double kCollision = 0.1;
  /// Coulomb friction of a floating body on a static solid (wood on stone, about).
  static constexpr double kFriction = 0.5;

 private:
  /// A floating body's contact with the static solids (tank, obstacles, meshes): where a point of its
  /// surface comes closer to one than l0 (the layer of water a particle needs: without it, the particles
  /// caught between a sinking box and the floor were squeezed out at 15 m/s), the body is moved back out
  /// along that solid's normal by the deepest such point's excess and loses its velocity into it (an
  /// inelastic contact) and, by Coulomb friction (kFriction), up to kFriction times that of its velocity
  /// along the surface; up to Dim times, for corners.
  void keepOffStaticSolids(MovingBody& m) const {
    if (!staticSolids_) return;
    if (m.probes.empty()) m.probes = surfaceProbes(m.body);
    for (int pass = 0; pass < Dim; ++pass) {
      double deepest = 0.0;
      Vec normal = Vec::Zero();
      for (const Vec& p : m.probes) {
        Vec n;
        const double phi =
            distance_(Vec(m.centre + p), n, std::numeric_limits<double>::infinity()) - this->l0_;
        if (phi < deepest && !n.isZero()) {
          deepest = phi;
          normal = n;
        }
      }
      if (deepest >= 0.0) return;
      m.centre -= deepest * normal;
      const double into = m.velocity.dot(normal);
      if (into < 0.0) {
        m.velocity -= into * normal;
        const Vec along = m.velocity - m.velocity.dot(normal) * normal;
        const double speed = along.norm();
        if (speed > 0.0) m.velocity -= std::min(1.0, -kFriction * into / speed) * along;
      }
    }
  }

  double reMax() const { return std::max(this->reGrad_, reLap_); }
  /// x lies further than `margin` from body m's bounding sphere: nothing of it reaches x (its distance and
  /// normal, seven evaluations of its shape, are not asked for every fluid particle).
  static bool beyond(const MovingBody& m, const Vec& x, double margin) {
    const double r = m.body.halfExtent(Dim).template head<Dim>().norm() + margin;
    return (x - m.centre).squaredNorm() > r * r;
  }

  /// A body's signed distance at `local` (from its centre) and its outward normal (central differences).
  double bodyDistance(const Body& b, const Vec& local, Vec& normal) const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    p.head<Dim>() = local;
    const double d = b.distance(p, Dim);
    const double h = 1e-4 * this->l0_;
    for (int a = 0; a < Dim; ++a) {
      Eigen::Vector3d q = p;
      q[a] += h;
      const double plus = b.distance(q, Dim);
      q[a] -= 2.0 * h;
      normal[a] = plus - b.distance(q, Dim);
    }
    const double length = normal.norm();
    normal = length > 0.0 ? Vec(normal / length) : Vec(Vec::Zero());
    return d;
  }

  /// The share of the virtual particles whose mirrored pressure P_i + rho0 g.r is not below zero, where it
  /// would be clamped as the mirrored walls clamp it (the dry wall above the water sees the air; its
  /// suction would draw the water up along it): those above particle i, about (1 - n.up) / 2 of a flat
  /// wall's, are wet up to the height P_i / (rho0 g), of the gradient radius.
  double wetShare(double pI, const WallTerms<Dim>& wall) const {
    const double g = this->gravity_.norm();
    if (g == 0.0) return 1.0;
    const double above = 0.5 * (1.0 + wall.normal.dot(this->gravity_) / g);
    const double wet = std::clamp(pI / (this->rho0_ * g * this->reGrad_), 0.0, 1.0);
    return 1.0 - above * (1.0 - wet);
  }

  std::function<double(const Vec&, Vec&, double)> distance_;
  bool staticSolids_;
  WallSlip slip_;
  double reLap_;
  DistanceWalls<Dim> walls_;
  std::vector<MovingBody> bodies_;
};

}  // namespace mpscave::sim::detail
