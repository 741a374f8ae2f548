// The MPS simulation: construction, the order of a step's phases, snapshots and diagnostics, and the
// state's checks (docs/method.md). The phases are in ParticleSetup.cpp, NeighbourPairs.cpp, Prediction.cpp
// and PressureStep.cpp; the class is MpsSimulation.hpp.

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "MpsSimulation.hpp"
#include "mpscave/sim/Errors.hpp"

namespace mpscave::sim {

const char* PhaseTimes::name(int phase) {
  static const char* names[] = {"neighbours", "number_density", "viscosity",
                                "assembly",   "solve",          "correction"};
  return phase >= 0 && phase < Count ? names[phase] : "?";
}

namespace detail {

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
  if (!scene.bodies.empty() && scene.walls != WallModel::Distance)
    throw InputError(scene.file, "/bodies", "moving bodies need distance walls (\"walls\": \"distance\")");
  if (scene.walls == WallModel::Distance)
    boundary_ = std::make_unique<DistanceWallModel<Dim>>(
        [this](const Vec& x, Vec& n, double normalWithin) { return solidDistance(x, n, normalWithin); },
        scene.tank || !scene.obstacles.empty() || !solids.empty(), scene.bodies, scene.wallSlip, scene.rho0,
        gravity_, l0_, reGrad_, reLap_);
  else
    boundary_ = std::make_unique<ParticleWalls<Dim>>(scene.wallPressure, scene.rho0, gravity_, l0_, reGrad_);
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
  // A body must start in the open: none of its surface points inside a static solid.
  for (std::size_t k = 0; k < scene.bodies.size(); ++k)
    for (const Vec& p : DistanceWallModel<Dim>::surfaceProbes(scene.bodies[k])) {
      const Vec at = scene.bodies[k].centreAt(0.0).head<Dim>() + p;
      Vec normal;
      if (solidDistance(at, normal, 0.0) < 0.0) {
        std::ostringstream m;
        m << "the body starts inside a solid (the tank's walls, an obstacle or a mesh): its surface point ("
          << at.transpose() << ") m is " << -solidDistance(at, normal, 0.0) << " m deep in it";
        throw InputError(scene.file, "/bodies/" + std::to_string(k), m.str());
      }
    }
  boundary_->prepare(domainMin_, domainMax_, Vec(latticeOrigin_.head<Dim>() + Vec::Constant(0.5 * l0_)));
  boundary_->setTime(0.0);
  bodyForce_.assign(scene.bodies.size(), Vec::Zero());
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
  // Distance walls: their map indexes a node every l0 over the domain and its margin (four bytes a node).
  const double nodes = span(scene_.domain, reMax_ + 2.0 * l0_, l0_, 2.0);
  if (distanceWalls() && nodes > static_cast<double>(kMaxGridCells))
    throw InputError(scene_.file, "/domain",
                     "the distance walls' map over the domain would have " + count(nodes) +
                         " nodes (every l0); at most " + count(kMaxGridCells) +
                         " (1 GiB): make the domain smaller or l0 larger");
}

template <int Dim>
StepReport MpsSimulation<Dim>::step(double limit) {
  StepReport report;
  applyOpenBoundaries(report);
  boundary_->setTime(time_);
  double dt = chooseTimeStep();
  if (limit < std::numeric_limits<double>::infinity())
    dt = limit / std::max(1.0, std::ceil(limit / dt - 1e-6));
  markDriven();
  try {
    // A rebuild for the viscosity because of long moves says the skin is short, as one after the collisions.
    const bool skinShort = scene_.nu > 0 && listForViscosity(report.emitted > 0 || report.removed > 0);
    predict(dt, report.emitted == 0 && report.removed == 0);
    checkMoved("prediction");
    boundary_->setTime(time_ + dt);  // the bodies where U* is: the collisions and process 2 see them there
    boundary_->moveFloating(dt);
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
  if (!scene_.bodies.empty()) boundary_->pushFloating(bodyForce_, dt);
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
Snapshot MpsSimulation<Dim>::snapshotHeader() const {
  Snapshot s;
  s.dimension = Dim;
  s.time = time_;
  s.step = step_;
  s.l0 = l0_;
  for (std::size_t k = 0; k < scene_.bodies.size(); ++k) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    c.head<Dim>() = boundary_->bodyCentre(k);
    s.bodyCentres.push_back(c);
  }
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
  for (std::size_t k = 0; k < scene_.bodies.size(); ++k) {
    BodyState b;
    b.name = scene_.bodies[k].name;
    b.centre.head<Dim>() = boundary_->bodyCentre(k);
    b.velocity.head<Dim>() = boundary_->bodyVelocity(k);
    b.force.head<Dim>() = bodyForce_[k];
    d.bodies.push_back(b);
  }
  return d;
}

// The class: its members defined here (the virtual ones among them, with the vtable) and in the class.
template class MpsSimulation<2>;
template class MpsSimulation<3>;

}  // namespace detail

std::unique_ptr<Simulation> Simulation::create(const Scene& scene, const std::vector<SolidShape>& solids) {
  if (scene.dimension == 2) return std::make_unique<detail::MpsSimulation<2>>(scene, solids);
  if (scene.dimension == 3) return std::make_unique<detail::MpsSimulation<3>>(scene, solids);
  throw std::invalid_argument("Simulation::create: dimension must be 2 or 3");
}

}  // namespace mpscave::sim
