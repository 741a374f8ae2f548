// The particles a scene starts with (fluid boxes, and the solid particles of particle walls), and the
// open boundaries: outflows remove water, inflows emit it (MpsSimulation.hpp).

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "MpsSimulation.hpp"

namespace mpscave::sim {
namespace detail {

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
  // Kinematic bodies likewise, where they start.
  auto inBody = [&](const Body& b, const Eigen::Vector3d& p) {
    return b.distance(p - b.centreAt(0.0), Dim) < kSolidMargin * l0_;
  };
  auto inSolid = [&](const Eigen::Vector3d& p) {
    for (const auto& s : solids)
      if (inside(s.bounds, p) && s.distance(p) < kSolidMargin * l0_) return true;
    for (const auto& b : scene_.bodies)
      if (inBody(b, p)) return true;
    return false;
  };
  std::vector<Vec> fx, fv;
  for (std::size_t k = 0; k < scene_.fluid.size(); ++k) {
    const FluidBox& f = scene_.fluid[k];
    std::size_t sites = 0, solidSites = 0;
    std::string solidName;
    forLattice(f.box, 0.0, [&](const Key&, const Eigen::Vector3d& p) {
      if (!inside(f.box, p)) return;
      ++sites;
      if (!inSolid(p)) {
        fx.push_back(p.head<Dim>());
        fv.push_back(f.velocity.head<Dim>());
        return;
      }
      ++solidSites;
      for (const auto& s : solids)
        if (solidName.empty() && inside(s.bounds, p) && s.distance(p) < kSolidMargin * l0_)
          solidName = s.name;
      for (const auto& b : scene_.bodies)
        if (solidName.empty() && inBody(b, p)) solidName = b.name;
    });
    // Water that fills round a solid loses the sites inside it; a box wholly inside one would be no water.
    if (sites > 0 && solidSites == sites)
      throw InputError(scene_.file, "/fluid/" + std::to_string(k),
                       "the fluid box lies wholly inside the solid '" + solidName +
                           "': none of its particles is in the water's space");
  }

  // Solid particles by lattice site; a wall site wins over a dummy site where solids meet.
  std::map<Key, std::pair<ParticleType, Vec>> solid;
  auto addSolid = [&](const Key& key, const Eigen::Vector3d& p, ParticleType t) {
    auto it = solid.find(key);
    if (it == solid.end())
      solid.emplace(key, std::make_pair(t, Vec(p.head<Dim>())));
    else if (t == ParticleType::Wall)
      it->second.first = t;
  };
  const bool solidParticles = boundary_->solidParticles();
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

// The members defined here, for both dimensions.
template void MpsSimulation<2>::generateParticles(const std::vector<SolidShape>& solids);
template void MpsSimulation<3>::generateParticles(const std::vector<SolidShape>& solids);
template void MpsSimulation<2>::computeWallDensity();
template void MpsSimulation<3>::computeWallDensity();
template void MpsSimulation<2>::appendParticle(const Vec& x, const Vec& v, ParticleType t);
template void MpsSimulation<3>::appendParticle(const Vec& x, const Vec& v, ParticleType t);
template void MpsSimulation<2>::compact(const std::vector<std::uint8_t>& keep);
template void MpsSimulation<3>::compact(const std::vector<std::uint8_t>& keep);
template void MpsSimulation<2>::applyOpenBoundaries(StepReport& report);
template void MpsSimulation<3>::applyOpenBoundaries(StepReport& report);
template void MpsSimulation<2>::markDriven();
template void MpsSimulation<3>::markDriven();

}  // namespace detail

}  // namespace mpscave::sim
