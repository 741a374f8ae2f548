#pragma once
// The scene meshes' signed distance sampled on a grid (MpsSimulation.hpp: the guard, the distance walls).

#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "mpscave/sim/Simulation.hpp"

#include "CellCorners.hpp"

namespace mpscave::sim::detail {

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

}  // namespace mpscave::sim::detail
