#pragma once
// Test helper: particles on a regular lattice, with neighbour lists from the project's grid.

#include <vector>

#include "mpscave/sim/NeighbourGrid.hpp"

namespace mpscave::sim::test {

template <int Dim>
struct Lattice {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  std::vector<Vec> x;
  std::vector<ParticleType> type;
  NeighbourLists lists;
  int side = 0;

  /// side^Dim fluid particles at spacing l0, listed to `radius`.
  Lattice(int sideCount, double l0, double radius) : side(sideCount) {
    const int total = Dim == 2 ? side * side : side * side * side;
    for (int k = 0; k < total; ++k) {
      Vec p;
      int rest = k;
      for (int a = 0; a < Dim; ++a) {
        p[a] = (rest % side) * l0;
        rest /= side;
      }
      x.push_back(p);
    }
    type.assign(x.size(), ParticleType::Fluid);
    NeighbourGrid<Dim> grid(Vec::Constant(-l0), Vec::Constant(side * l0), radius);
    std::vector<std::uint32_t> order;
    grid.computeOrder(x, order);
    std::vector<Vec> sorted;
    for (auto o : order) sorted.push_back(x[o]);
    x = sorted;
    grid.buildLists(x, type, kAllTypes, radius * 1.0001, lists);
  }

  /// Index of the particle nearest the lattice centre.
  std::size_t centre() const {
    Vec c = Vec::Constant((side - 1) * 0.5 * (x.back() - x.front()).maxCoeff() / (side - 1));
    std::size_t best = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      if ((x[i] - c).norm() < (x[best] - c).norm()) best = i;
    return best;
  }
};

}  // namespace mpscave::sim::test
