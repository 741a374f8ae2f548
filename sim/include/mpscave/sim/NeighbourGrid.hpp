#pragma once
// Uniform cell grid for neighbour search, built once per step. It also gives the cell order in which
// the simulation stores its particles, so that neighbours sit close in memory.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "mpscave/sim/Particles.hpp"

namespace mpscave::sim {

/// Neighbour lists in compressed rows: the neighbours of i are indices[offsets[i] .. offsets[i+1]).
struct NeighbourLists {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> indices;
  NeighbourRange of(std::size_t i) const {
    return {indices.data() + offsets[i], indices.data() + offsets[i + 1]};
  }
};

/// Lists with more entries than their 32-bit offsets index (thrown by the grid instead of wrapping around).
class NeighbourListOverflow : public std::length_error {
 public:
  using std::length_error::length_error;
};

/// How buildLists scans the candidates on this processor, for benchmark reports: "eight at a time (AVX2)"
/// or "one at a time".
const char* neighbourScanDescription();

template <int Dim>
class NeighbourGrid {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;

  /// Cells of edge >= cellSize (m) covering [lower, upper]; positions outside are a caller error.
  NeighbourGrid(const Vec& lower, const Vec& upper, double cellSize);

  /// New cell edge (m) over the same box; the next computeOrder or buildLists bins with it.
  void setCellSize(double cellSize);

  bool contains(const Vec& x) const;

  /// Cell-order permutation of the particles: order[k] is the old index of the particle that goes to
  /// position k. Stable, so that equal runs give equal orders.
  void computeOrder(const std::vector<Vec>& x, std::vector<std::uint32_t>& order);

  /// Bins the particles and lists, for every particle whose type is in `centres`, all other particles
  /// closer than `radius` (m), in increasing index order. Fastest for particles in cell order (as
  /// computeOrder leaves them); particles that moved since are found too. Particles of the types in
  /// `nearFluidOnly` get a list only when a cell within `radius` holds a fluid particle (so every one with
  /// fluid closer than the radius has one; dry walls need none).
  /// `sorted`: x is what the last computeOrder was given, permuted by its order, so the bins it made still
  /// hold (once). Parallel (TBB).
  void buildLists(const std::vector<Vec>& x, const std::vector<ParticleType>& type, TypeMask centres,
                  double radius, NeighbourLists& out, TypeMask nearFluidOnly = 0, bool sorted = false);

  /// Lists again, as buildLists, in the bins the last buildLists made, for particles that have moved at
  /// most `moved` (m) since: the search reaches that much further instead of binning again, so particles
  /// binned in cell order stay so and list as fast as after a sort, in increasing index order.
  void relist(const std::vector<Vec>& x, const std::vector<ParticleType>& type, TypeMask centres,
              double radius, NeighbourLists& out, TypeMask nearFluidOnly, double moved);

  /// After the particles in `movers` (sorted, list centres) moved, and every particle at most `moved` (m)
  /// since the last lists, in their bins: lists again the movers and every list centre now closer than
  /// `radius` to one (its list may lack the mover), as relist would, and keeps the other lists as `out`
  /// holds them. For a few movers: the cost is their lists and their neighbours', plus a copy of the rest.
  /// Returns how many particles were listed again.
  std::size_t repair(const std::vector<Vec>& x, const std::vector<ParticleType>& type, TypeMask centres,
                     double radius, NeighbourLists& out, double moved,
                     const std::vector<std::uint32_t>& movers);

  double cellSize() const { return cellSize_; }

  /// Whether buildLists may scan eight candidates at a time (on by default; the lists are the same either
  /// way, bit for bit, which the tests check by turning it off).
  void setVectorScan(bool on) { vectorScan_ = on; }

 private:
  std::int64_t cellOf(const Vec& x) const;
  void bin(const std::vector<Vec>& x);
  /// The lists in the current bins, reaching radius + moved.
  void listInBins(const std::vector<Vec>& x, const std::vector<ParticleType>& type, TypeMask centres,
                  double radius, double moved, NeighbourLists& out, TypeMask nearFluidOnly);
  /// Lists one particle: lister(...)(i, buffer, used) appends i's list to buffer from `used` on and returns
  /// the new end. The AVX2 scan's coordinates are prepared for x here.
  auto lister(const std::vector<Vec>& x, const std::vector<ParticleType>& type, double radius, double moved,
              TypeMask nearFluidOnly);
  /// order[k]: the particle at position k when the binned particles are sorted by cell (stable).
  void orderByCell(std::vector<std::uint32_t>& order);

  Vec lower_, upper_;
  double cellSize_ = 0.0;
  Eigen::Matrix<std::int64_t, Dim, 1> dims_;
  /// Cell index = sum of the cell's coordinates times these. Axis 0 is contiguous (cell rows); in 3D
  /// the longer of the other two axes is the slowest, so that contiguous ranges of cells (and of
  /// particles in cell order, and of the pressure matrix's rows) are slabs across the domain's long
  /// side: few cells on their faces in a wide, shallow room.
  Eigen::Matrix<std::int64_t, Dim, 1> stride_;
  int slowAxis_ = Dim - 1, middleAxis_ = Dim == 3 ? 1 : 0;
  /// The first particle (in bin order) of cell c: the particles of c are cellBegin(c) .. cellBegin(c + 1).
  std::uint32_t cellBegin(std::int64_t c) const {
    const std::int64_t k =
        std::clamp<std::int64_t>(c - cellBase_, 0, static_cast<std::int64_t>(cellStart_.size()) - 1);
    return cellStart_[static_cast<std::size_t>(k)];
  }
  /// cellStart_[k]: the particles in cells before cellBase_ + k. Held from the first cell with a particle
  /// (cellBase_) to one past the last: before it 0, after it all.
  std::vector<std::uint32_t> cellStart_;
  std::int64_t cellBase_ = 0;
  std::vector<std::int64_t> cellOfParticle_;
  std::vector<std::int64_t> sortedCells_;  ///< cellOfParticle_ in the order computeOrder gave
  std::vector<std::uint32_t> next_;
  std::vector<std::uint32_t> inCellOrder_;  ///< particle indices by cell, where they are out of order
  bool indirect_ = false;                   ///< the bins are out of index order (inCellOrder_ holds them)
  std::vector<std::uint8_t> cellHasFluid_, dilated_;
  std::vector<std::vector<std::uint32_t>> chunkLists_;  ///< per chunk of particles, reused step to step
  std::vector<std::size_t> chunkUsed_;                  ///< entries of each chunk's list in use
  // repair's scratch: the lists before it; per particle, its new list's length (or kKept) and where it lies
  static constexpr std::uint32_t kKept = 0xffffffffu, kPending = 0xfffffffeu;
  NeighbourLists kept_;
  std::vector<std::uint32_t> redoLength_, near_, moverLists_;
  std::vector<const std::uint32_t*> redoFrom_;
  std::vector<float> scan_[Dim];  ///< coordinates relative to lower_, single precision, for the vector scan
  bool vectorScan_ = true;
};

}  // namespace mpscave::sim
