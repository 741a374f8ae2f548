// The cell grid finds exactly the pairs a brute-force search finds, in increasing index order, also for
// particles that moved since they were sorted.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "mpscave/sim/NeighbourGrid.hpp"

using namespace mpscave::sim;

/// Particles (positions and types) permuted into the grid's cell order, as the simulation keeps them.
template <int Dim>
struct CellOrdered {
  std::vector<Eigen::Matrix<double, Dim, 1>> x;
  std::vector<ParticleType> type;
};
template <int Dim>
CellOrdered<Dim> inCellOrder(NeighbourGrid<Dim>& grid, const std::vector<Eigen::Matrix<double, Dim, 1>>& x,
                             const std::vector<ParticleType>& type) {
  std::vector<std::uint32_t> order;
  grid.computeOrder(x, order);
  CellOrdered<Dim> sorted;
  for (auto o : order) {
    sorted.x.push_back(x[o]);
    sorted.type.push_back(type[o]);
  }
  return sorted;
}

/// `moved`: the particles are moved by up to this far (m) after the sort and listed where they are then,
/// out of cell order (as after the collisions, or for lists at the previous positions). `cellFraction`: the
/// cell edge over the radius (the simulation's 0.52 searches two cells each way). `vectorScan`: the grid
/// may scan eight candidates at a time (where the processor has AVX2), or scans one at a time.
/// `upper`: the box's far corner (the unit box by default; its longer axis after the first is the slowest
/// of the cell order). `keepBins`: listed once where sorted, then moved and listed again in those bins
/// (relist, as after the collisions).
template <int Dim>
void checkAgainstBruteForce(int count, double moved = 0.0, double cellFraction = 1.0, bool vectorScan = true,
                            Eigen::Matrix<double, Dim, 1> upper = Eigen::Matrix<double, Dim, 1>::Ones(),
                            bool keepBins = false) {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec> x(count);
  for (auto& p : x)
    for (int a = 0; a < Dim; ++a) p[a] = u(rng) * upper[a];
  std::vector<ParticleType> type(count, ParticleType::Fluid);
  for (int i = 0; i < count; i += 7) type[i] = ParticleType::Dummy;  // dummies get no list of their own
  const double radius = 0.11;
  NeighbourGrid<Dim> grid(Vec::Zero(), upper, cellFraction * radius);
  grid.setVectorScan(vectorScan);
  auto [sorted, sortedType] = inCellOrder(grid, x, type);
  NeighbourLists lists;
  if (keepBins) grid.buildLists(sorted, sortedType, kPressureTypes, radius, lists, 0, true);
  std::uniform_real_distribution<double> shift(-moved, moved);
  for (auto& p : sorted)
    for (int a = 0; a < Dim; ++a) p[a] = std::clamp(p[a] + shift(rng), 0.0, upper[a]);
  if (keepBins)
    grid.relist(sorted, sortedType, kPressureTypes, radius, lists, 0, moved * std::sqrt(double(Dim)));
  else
    grid.buildLists(sorted, sortedType, kPressureTypes, radius, lists);
  for (int i = 0; i < count; ++i) {
    std::vector<std::uint32_t> expected;
    if (sortedType[i] != ParticleType::Dummy)
      for (int j = 0; j < count; ++j)
        if (j != i && (sorted[j] - sorted[i]).norm() < radius)
          expected.push_back(static_cast<std::uint32_t>(j));
    const auto range = lists.of(i);
    std::vector<std::uint32_t> found(range.begin(), range.end());
    EXPECT_TRUE(std::is_sorted(found.begin(), found.end())) << "particle " << i;
    EXPECT_EQ(found, expected) << "particle " << i;
  }
}

TEST(NeighbourGrid, MatchesBruteForce2D) {
  checkAgainstBruteForce<2>(600);
}
TEST(NeighbourGrid, MatchesBruteForce3D) {
  checkAgainstBruteForce<3>(900);
}
TEST(NeighbourGrid, MatchesBruteForceForParticlesThatMovedSinceTheSort) {
  // Half a cell: many particles now sit in a neighbouring cell's index range (the lists once missed
  // their neighbours there, and the pressure matrix lost its symmetry).
  checkAgainstBruteForce<2>(600, 0.055);
  checkAgainstBruteForce<3>(900, 0.055);
}

TEST(NeighbourGrid, RelistInTheSortsBinsMatchesBruteForceAfterTheParticlesMoved) {
  // The collisions' rebuild: the bins of the sort kept, the search reaching as far as a particle moved.
  const Eigen::Vector2d square(1.0, 1.0);
  const Eigen::Vector3d room(1.0, 1.6, 0.35);
  checkAgainstBruteForce<2>(1500, 0.03, 0.52, true, square, true);
  checkAgainstBruteForce<3>(3000, 0.03, 0.52, true, room, true);
  checkAgainstBruteForce<3>(3000, 0.03, 0.52, false, room, true);
  checkAgainstBruteForce<3>(900, 0.055, 1.0, true, Eigen::Vector3d::Ones(), true);
}

TEST(NeighbourGrid, RepairListsTheMoversAndTheirNewNeighboursAgainAndKeepsTheOtherLists) {
  // After the collisions moved a few particles (the others not): the movers' lists and those of every
  // particle now within the radius of a mover are what brute force gives; every other list is kept as
  // it was and still holds every particle within the radius.
  using Vec = Eigen::Vector3d;
  const Vec room(1.0, 1.6, 0.35);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec> x(3000);
  for (auto& p : x) p = room.cwiseProduct(Vec(u(rng), u(rng), u(rng)));
  std::vector<ParticleType> type(x.size(), ParticleType::Fluid);
  for (std::size_t i = 0; i < x.size(); i += 7) type[i] = ParticleType::Dummy;
  const double radius = 0.11, moved = 0.05;
  NeighbourGrid<3> grid(Vec::Zero(), room, 0.52 * radius);
  auto [sorted, sortedType] = inCellOrder(grid, x, type);
  NeighbourLists lists;
  grid.buildLists(sorted, sortedType, kPressureTypes, radius, lists, 0, true);
  const NeighbourLists before = lists;
  std::vector<std::uint32_t> movers;
  std::uniform_real_distribution<double> shift(-moved, moved);
  for (std::size_t i = 3; i < x.size(); i += 61) {
    if (sortedType[i] != ParticleType::Fluid) continue;
    movers.push_back(static_cast<std::uint32_t>(i));
    for (int a = 0; a < 3; ++a) sorted[i][a] = std::clamp(sorted[i][a] + shift(rng), 0.0, room[a]);
  }
  const std::size_t relisted =
      grid.repair(sorted, sortedType, kPressureTypes, radius, lists, moved * std::sqrt(3.0), movers);
  std::size_t expectedRelisted = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::vector<std::uint32_t> expected;
    bool nearMover = false;
    if (sortedType[i] != ParticleType::Dummy)
      for (std::size_t j = 0; j < x.size(); ++j)
        if (j != i && (sorted[j] - sorted[i]).norm() < radius) {
          expected.push_back(static_cast<std::uint32_t>(j));
          nearMover = nearMover || std::binary_search(movers.begin(), movers.end(), j);
        }
    const bool mover = std::binary_search(movers.begin(), movers.end(), i);
    const auto range = lists.of(i);
    const std::vector<std::uint32_t> found(range.begin(), range.end());
    if (mover || nearMover) {
      ++expectedRelisted;
      EXPECT_EQ(found, expected) << "particle " << i << (mover ? " (a mover)" : " (near a mover)");
    } else {
      const auto old = before.of(i);
      EXPECT_EQ(found, std::vector<std::uint32_t>(old.begin(), old.end())) << "particle " << i << " (kept)";
      EXPECT_TRUE(std::includes(found.begin(), found.end(), expected.begin(), expected.end()))
          << "particle " << i;
    }
  }
  EXPECT_GT(movers.size(), 30u);
  EXPECT_EQ(relisted, expectedRelisted);
}

TEST(NeighbourGrid, MatchesBruteForceWithCellsOfHalfTheRadius) {
  checkAgainstBruteForce<2>(1500, 0.0, 0.52);
  checkAgainstBruteForce<3>(3000, 0.0, 0.52);
  checkAgainstBruteForce<3>(3000, 0.03, 0.52);
  checkAgainstBruteForce<3>(3000, 0.0, 0.3);
}

TEST(NeighbourGrid, MatchesBruteForceInAWideShallowBox) {
  // Longer along y than along z (a room): y is the slowest axis of the cell order, and the rows of cells
  // must still come in increasing index order.
  const Eigen::Vector3d room(1.0, 1.6, 0.35);
  checkAgainstBruteForce<3>(2000, 0.0, 0.52, true, room);
  checkAgainstBruteForce<3>(2000, 0.03, 0.52, true, room);
  checkAgainstBruteForce<3>(2000, 0.0, 0.52, false, room);
}

TEST(NeighbourGrid, TheScalarScanMatchesBruteForceToo) {
  checkAgainstBruteForce<2>(1500, 0.0, 0.52, false);
  checkAgainstBruteForce<3>(3000, 0.0, 0.52, false);
  checkAgainstBruteForce<3>(900, 0.055, 1.0, false);
}

/// Pairs at a hair under the radius, along and across the cell rows, with the simulation's cells.
void checkLatticeJustInsideTheRadius(bool vectorScan) {
  using Vec = Eigen::Vector3d;
  const double l0 = 0.01, radius = 2.0 * l0 * (1.0 + 1e-9);
  std::vector<Vec> x;
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i) x.emplace_back(0.003 + i * l0, 0.003 + j * l0, 0.003 + k * l0);
  NeighbourGrid<3> grid(Vec::Zero(), Vec::Constant(0.13), 0.52 * radius);
  grid.setVectorScan(vectorScan);
  const std::vector<ParticleType> type(x.size(), ParticleType::Fluid);
  const std::vector<Vec> sorted = inCellOrder(grid, x, type).x;
  NeighbourLists lists;
  grid.buildLists(sorted, type, kAllTypes, radius, lists, 0, true);
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    std::size_t expected = 0;
    for (std::size_t j = 0; j < sorted.size(); ++j)
      expected += j != i && (sorted[j] - sorted[i]).squaredNorm() < radius * radius;
    EXPECT_EQ(lists.offsets[i + 1] - lists.offsets[i], expected) << "particle " << i;
  }
}

TEST(NeighbourGrid, FindsLatticeNeighboursJustInsideTheRadius) {
  // Pairs at a hair under the radius, along and across the cell rows, with the simulation's cells: the
  // vector scan's single precision cannot tell them from pairs a hair over, so it must ask double
  // precision (and the scalar scan must agree).
  for (bool vectorScan : {true, false}) {
    SCOPED_TRACE(vectorScan ? "vector scan" : "scalar scan");
    checkLatticeJustInsideTheRadius(vectorScan);
  }
}

TEST(NeighbourGrid, WallsGetListsOnlyWithinReachOfFluidCells) {
  // Fluid in the middle of a box of walls: a wall gets its (complete) list when its cell lies within
  // ceil(radius / cell) cells of a cell holding fluid along every axis, and none otherwise; so every wall
  // with fluid closer than the radius has one (the simulation gives the others their number density from
  // walls and dummies alone).
  using Vec = Eigen::Vector3d;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double radius = 0.06, cell = 0.52 * radius;
  std::vector<Vec> x(6000);
  std::vector<ParticleType> type;
  for (auto& p : x) {
    p = Vec(u(rng), u(rng), u(rng));
    const bool inside =
        p.x() > 0.35 && p.x() < 0.6 && p.y() > 0.3 && p.y() < 0.7 && p.z() > 0.4 && p.z() < 0.6;
    type.push_back(inside ? ParticleType::Fluid : ParticleType::Wall);
  }
  NeighbourGrid<3> grid(Vec::Zero(), Vec::Ones(), cell);
  const auto [sorted, sortedType] = inCellOrder(grid, x, type);
  NeighbourLists lists;
  grid.buildLists(sorted, sortedType, kPressureTypes, radius, lists, maskOf(ParticleType::Wall), true);
  auto cellOf = [&](const Vec& p) { return Eigen::Vector3i((p / cell).cast<int>()); };
  const int grow = static_cast<int>(std::ceil(radius / cell));
  int listed = 0, unlisted = 0, wet = 0;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sortedType[i] != ParticleType::Wall) continue;
    bool near = false;
    for (std::size_t j = 0; j < sorted.size() && !near; ++j)
      near = sortedType[j] == ParticleType::Fluid &&
             (cellOf(sorted[i]) - cellOf(sorted[j])).cwiseAbs().maxCoeff() <= grow;
    std::size_t expected = 0;
    bool fluidWithin = false;
    for (std::size_t j = 0; j < sorted.size(); ++j) {
      const bool within = j != i && (sorted[j] - sorted[i]).norm() < radius;
      expected += near && within;
      fluidWithin = fluidWithin || (within && sortedType[j] == ParticleType::Fluid);
    }
    EXPECT_EQ(lists.offsets[i + 1] - lists.offsets[i], expected) << "wall particle " << i;
    EXPECT_TRUE(near || !fluidWithin) << "wall particle " << i << " has fluid within the radius";
    (near ? listed : unlisted) += 1;
    wet += fluidWithin;
  }
  EXPECT_GT(wet, 50);
  EXPECT_GT(listed, 2 * wet);
  EXPECT_GT(unlisted, 100);
}

TEST(NeighbourGrid, CellOrderKeepsNeighboursClose) {
  // After sorting, most listed neighbours sit within a small index distance (memory locality).
  using Vec = Eigen::Vector2d;
  std::vector<Vec> x;
  for (int j = 0; j < 60; ++j)
    for (int i = 0; i < 60; ++i) x.emplace_back((59 - i) * 0.01, (59 - j) * 0.01);  // reversed input order
  NeighbourGrid<2> grid(Vec::Zero(), Vec::Constant(0.6), 0.031);
  const std::vector<ParticleType> type(x.size(), ParticleType::Fluid);
  const std::vector<Vec> sorted = inCellOrder(grid, x, type).x;
  NeighbourLists lists;
  grid.buildLists(sorted, type, kAllTypes, 0.031, lists);
  double sum = 0;
  for (std::size_t i = 0; i < sorted.size(); ++i)
    for (auto j : lists.of(i)) sum += std::abs(static_cast<double>(j) - static_cast<double>(i));
  const double meanDistance = sum / static_cast<double>(lists.indices.size());
  EXPECT_LT(meanDistance, 0.1 * static_cast<double>(x.size()));
}
