#pragma once
// The signed distance of a scene's box solids, exact and closed-form: the tank's walls and the box
// obstacles, whose surfaces are the box faces (wall particle centres l0/2 behind them, water l0/2 in
// front). The step keeps fluid out of them with it, as it does with the meshes' sampled field: wall
// particles only repel through pressure and collisions, and at large steps a particle can pass between
// them (3D still water at a 0.02 s step sank through a tank's corner).
//
// A tank's solid is its outer box (the cavity grown by the wall thickness on its closed sides) less its
// cavity (the inner box, reaching to infinity through its open sides): phi = max(phi_outer, -phi_cavity),
// the intersection's distance, exact inside the walls and in the cavity, a lower bound outside near the
// walls' outer edges. An obstacle's is its box's. Positive outside the solid, negative inside.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "mpscave/sim/Scene.hpp"

namespace mpscave::sim {

template <int Dim>
class SolidBoxes {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;

  /// A box's signed distance at x and its gradient, the outward unit normal (that of the nearest face
  /// inside; towards x from the nearest point outside). Infinite bounds are open.
  struct Span {
    Vec lo, hi;
    double distance(const Vec& x, Vec& normal) const {
      Vec q, side;
      for (int a = 0; a < Dim; ++a) {
        const double below = lo[a] - x[a], above = x[a] - hi[a];
        q[a] = std::max(below, above);
        side[a] = below > above ? -1.0 : 1.0;
      }
      const Vec out = q.cwiseMax(0.0);
      const double outside = out.norm();
      normal.setZero();
      if (outside > 0.0) {
        normal = out.cwiseProduct(side) / outside;
        return outside;
      }
      int nearest = 0;
      for (int a = 1; a < Dim; ++a)
        if (q[a] > q[nearest]) nearest = a;
      normal[nearest] = side[nearest];
      return q[nearest];
    }
  };

  SolidBoxes() = default;
  /// The tank (if any) with walls `thickness` thick, and the obstacles.
  SolidBoxes(const Tank* tank, double thickness, const std::vector<Box>& obstacles) {
    constexpr double kOpen = std::numeric_limits<double>::infinity();
    if (tank) {
      hasTank_ = true;
      for (int a = 0; a < Dim; ++a) {
        const bool openLow = tank->isOpen(a, false, Dim), openHigh = tank->isOpen(a, true, Dim);
        cavity_.lo[a] = openLow ? -kOpen : tank->inner.min[a];
        cavity_.hi[a] = openHigh ? kOpen : tank->inner.max[a];
        outer_.lo[a] = tank->inner.min[a] - (openLow ? 0.0 : thickness);
        outer_.hi[a] = tank->inner.max[a] + (openHigh ? 0.0 : thickness);
      }
    }
    for (const Box& b : obstacles) obstacles_.push_back({b.min.head<Dim>(), b.max.head<Dim>()});
  }
  bool empty() const { return !hasTank_ && obstacles_.empty(); }

  /// Whether x is in the open: inside the tank's cavity (or there is no tank) and outside every obstacle,
  /// where the distance is positive. The quick test for the many particles away from any solid.
  bool clear(const Vec& x) const {
    if (hasTank_)
      for (int a = 0; a < Dim; ++a)
        if (!(x[a] > cavity_.lo[a] && x[a] < cavity_.hi[a])) return false;
    for (const Span& o : obstacles_) {
      bool in = true;
      for (int a = 0; a < Dim; ++a) in = in && x[a] >= o.lo[a] && x[a] <= o.hi[a];
      if (in) return false;
    }
    return true;
  }

  /// The smallest signed distance at x over the solids (m; +infinity with none), and its outward normal.
  double distance(const Vec& x, Vec& normal) const {
    double phi = std::numeric_limits<double>::infinity();
    normal.setZero();
    Vec n;
    if (hasTank_) {
      Vec nOuter;
      const double outer = outer_.distance(x, nOuter), cavity = -cavity_.distance(x, n);
      phi = std::max(outer, cavity);
      normal = outer > cavity ? nOuter : Vec(-n);
    }
    for (const Span& o : obstacles_) {
      const double d = o.distance(x, n);
      if (d < phi) {
        phi = d;
        normal = n;
      }
    }
    return phi;
  }

 private:
  bool hasTank_ = false;
  Span cavity_{}, outer_{};
  std::vector<Span> obstacles_;
};

}  // namespace mpscave::sim
