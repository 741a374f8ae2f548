#include "mpscave/sim/NeighbourGrid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace mpscave::sim {

namespace {
constexpr std::int64_t kDilationWidth = 256;  // neighbouring lines swept together by one task
}  // namespace

template <int Dim>
NeighbourGrid<Dim>::NeighbourGrid(const Vec& lower, const Vec& upper, double cellSize)
    : lower_(lower), upper_(upper) {
  setCellSize(cellSize);
}

template <int Dim>
void NeighbourGrid<Dim>::setCellSize(double cellSize) {
  cellSize_ = cellSize;
  for (int a = 0; a < Dim; ++a)
    dims_[a] = std::max<std::int64_t>(
        1, static_cast<std::int64_t>(std::ceil((upper_[a] - lower_[a]) / cellSize)) + 1);
  sortedCells_.clear();
}

template <int Dim>
bool NeighbourGrid<Dim>::contains(const Vec& x) const {
  for (int a = 0; a < Dim; ++a) {
    const double c = (x[a] - lower_[a]) / cellSize_;
    if (!(c >= 0.0) || !(c < static_cast<double>(dims_[a]))) return false;
  }
  return true;
}

template <int Dim>
std::int64_t NeighbourGrid<Dim>::cellOf(const Vec& x) const {
  std::int64_t cell = 0;
  for (int a = Dim - 1; a >= 0; --a) {
    const auto c = static_cast<std::int64_t>((x[a] - lower_[a]) / cellSize_);
    assert(c >= 0 && c < dims_[a] && "NeighbourGrid::cellOf: position outside the grid");
    cell = cell * dims_[a] + c;
  }
  return cell;
}

template <int Dim>
void NeighbourGrid<Dim>::bin(const std::vector<Vec>& x) {
  const std::int64_t cells = dims_.prod();
  cellOfParticle_.resize(x.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, x.size(), 4096), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) cellOfParticle_[i] = cellOf(x[i]);
  });
  cellStart_.assign(static_cast<std::size_t>(cells) + 1, 0);
  for (std::int64_t c : cellOfParticle_) ++cellStart_[static_cast<std::size_t>(c) + 1];
  for (std::size_t c = 1; c < cellStart_.size(); ++c) cellStart_[c] += cellStart_[c - 1];
}

template <int Dim>
void NeighbourGrid<Dim>::orderByCell(std::vector<std::uint32_t>& order) {
  // Counting sort of the binned particles by cell (stable).
  next_.assign(cellStart_.begin(), cellStart_.end() - 1);
  order.resize(cellOfParticle_.size());
  for (std::size_t i = 0; i < cellOfParticle_.size(); ++i)
    order[next_[static_cast<std::size_t>(cellOfParticle_[i])]++] = static_cast<std::uint32_t>(i);
}

template <int Dim>
void NeighbourGrid<Dim>::computeOrder(const std::vector<Vec>& x, std::vector<std::uint32_t>& order) {
  bin(x);
  orderByCell(order);
  // The bins as they are after the caller's permutation, for buildLists(..., sorted = true).
  sortedCells_.resize(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) sortedCells_[k] = cellOfParticle_[order[k]];
}

template <int Dim>
void NeighbourGrid<Dim>::buildLists(const std::vector<Vec>& x, const std::vector<ParticleType>& type,
                                    TypeMask centres, double radius, NeighbourLists& out,
                                    TypeMask nearFluidOnly, bool sorted) {
  if (sorted) {
    assert(sortedCells_.size() == x.size() && "NeighbourGrid::buildLists: sorted without computeOrder");
    cellOfParticle_.swap(sortedCells_);  // cellStart_ already counts these cells
    sortedCells_.clear();
  } else {
    bin(x);
  }
  // Particles out of cell order (moved since they were sorted: the collisions' rebuild, lists at the
  // previous positions) are reached through a cell-ordered index, and each list is sorted after.
  const bool indirect = !sorted && !std::is_sorted(cellOfParticle_.begin(), cellOfParticle_.end());
  if (indirect) orderByCell(inCellOrder_);
  if (nearFluidOnly) {
    // Cells within a list radius of a cell holding fluid: every particle with fluid in its list. A
    // separable dilation, one sweep per axis, over the box of the fluid cells grown by that reach only:
    // the rest of the grid (the air of a tall domain, dry solids) stays unmarked without being swept.
    const std::size_t cells = cellStart_.size() - 1;
    cellHasFluid_.assign(cells, 0);
    dilated_.assign(cells, 0);
    const std::int64_t grow = static_cast<std::int64_t>(std::ceil(radius / cellSize_));
    // The box from the fluid's extent: a cell index grows with the position, so the extreme positions
    // lie in the extreme cells.
    Vec low = Vec::Constant(std::numeric_limits<double>::infinity()), high = -low;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (type[i] != ParticleType::Fluid) continue;
      cellHasFluid_[static_cast<std::size_t>(cellOfParticle_[i])] = 1;
      low = low.cwiseMin(x[i]);
      high = high.cwiseMax(x[i]);
    }
    if (low[0] <= high[0]) {
      std::int64_t lo[Dim], hi[Dim], stride[Dim];
      for (int a = 0; a < Dim; ++a) {
        lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>((low[a] - lower_[a]) / cellSize_) - grow);
        hi[a] = std::min<std::int64_t>(dims_[a] - 1,
                                       static_cast<std::int64_t>((high[a] - lower_[a]) / cellSize_) + grow);
        stride[a] = a == 0 ? 1 : stride[a - 1] * dims_[a - 1];
      }
      auto extent = [&](int a) { return hi[a] - lo[a] + 1; };
      for (int a = 0; a < Dim; ++a) {
        // Lines along axis a through the box: distance to the last fluid cell seen, forward then
        // backward. Along axis 0 a line is contiguous; along the others, lines next to each other in
        // axis 0 are swept together, cell row by cell row, so memory is read in order on every axis
        // (a sweep cell by cell along the last axis took about a sixth of the 3D neighbour phase).
        const bool grouped = a > 0;
        const std::int64_t width = grouped ? std::min(extent(0), kDilationWidth) : 1;
        const std::int64_t chunks = grouped ? (extent(0) + width - 1) / width : 1;
        std::int64_t tasks = chunks;
        for (int b = 1; b < Dim; ++b)
          if (b != a) tasks *= extent(b);
        const std::int64_t n = extent(a), step = stride[a];
        tbb::parallel_for(std::int64_t(0), tasks, [&](std::int64_t task) {
          std::int64_t start = lo[a] * step, lines = 1;
          if (grouped) {
            const std::int64_t first = lo[0] + (task % chunks) * width;
            lines = std::min(width, hi[0] + 1 - first);
            start += first;
            task /= chunks;
          }
          for (int b = 1; b < Dim; ++b) {
            if (b == a) continue;
            start += (lo[b] + task % extent(b)) * stride[b];
            task /= extent(b);
          }
          std::int64_t since[kDilationWidth];
          std::fill(since, since + lines, grow + 1);
          for (std::int64_t k = 0; k < n; ++k) {
            const auto c = static_cast<std::size_t>(start + k * step);
            for (std::int64_t l = 0; l < lines; ++l) {
              const auto q = c + static_cast<std::size_t>(l);
              since[l] = cellHasFluid_[q] ? 0 : since[l] + 1;
              dilated_[q] = since[l] <= grow;
            }
          }
          std::fill(since, since + lines, grow + 1);
          for (std::int64_t k = n - 1; k >= 0; --k) {
            const auto c = static_cast<std::size_t>(start + k * step);
            for (std::int64_t l = 0; l < lines; ++l) {
              const auto q = c + static_cast<std::size_t>(l);
              since[l] = cellHasFluid_[q] ? 0 : since[l] + 1;
              dilated_[q] = dilated_[q] || since[l] <= grow;
            }
          }
        });
        cellHasFluid_.swap(dilated_);
      }
    }
  }

  const double r2 = radius * radius;
  const int reach = static_cast<int>(std::ceil(radius / cellSize_));
  const std::size_t n = x.size();
  out.offsets.assign(n + 1, 0);

  // Lists the particles within the radius of particle i into `list` from index `used` on, cell row by cell
  // row (growing it as needed); returns the new end. Each candidate is written and the end advanced by
  // the comparison's result, without a branch: about a quarter pass, too unpredictable to branch on.
  auto listOne = [&](std::size_t i, std::vector<std::uint32_t>& list, std::size_t used) {
    if ((maskOf(type[i]) & nearFluidOnly) && !cellHasFluid_[static_cast<std::size_t>(cellOfParticle_[i])])
      return used;
    const Vec xi = x[i];
    Eigen::Matrix<std::int64_t, Dim, 1> lo, hi;
    for (int a = 0; a < Dim; ++a) {
      const auto c = static_cast<std::int64_t>((xi[a] - lower_[a]) / cellSize_);
      lo[a] = std::max<std::int64_t>(0, c - reach);
      hi[a] = std::min<std::int64_t>(dims_[a] - 1, c + reach);
    }
    const auto self = static_cast<std::uint32_t>(i);
    // Rows along axis 0 are contiguous in cell order: scan each row's cell range in one sweep.
    auto row = [&](std::int64_t base) {
      const std::uint32_t b = cellStart_[static_cast<std::size_t>(base + lo[0])];
      const std::uint32_t e = cellStart_[static_cast<std::size_t>(base + hi[0] + 1)];
      if (list.size() < used + (e - b)) list.resize(2 * (used + (e - b)));
      std::uint32_t* slot = list.data();
      auto scan = [&](auto particleAt) {
        for (std::uint32_t k = b; k < e; ++k) {
          const std::uint32_t j = particleAt(k);
          slot[used] = j;
          used += static_cast<std::size_t>(((x[j] - xi).squaredNorm() < r2) & (j != self));
        }
      };
      if (indirect)
        scan([&](std::uint32_t k) { return inCellOrder_[k]; });
      else
        scan([](std::uint32_t k) { return k; });
    };
    const std::size_t first = used;
    if constexpr (Dim == 2) {
      for (std::int64_t cy = lo[1]; cy <= hi[1]; ++cy) row(cy * dims_[0]);
    } else {
      for (std::int64_t cz = lo[2]; cz <= hi[2]; ++cz)
        for (std::int64_t cy = lo[1]; cy <= hi[1]; ++cy) row((cz * dims_[1] + cy) * dims_[0]);
    }
    if (indirect)
      std::sort(list.begin() + static_cast<std::ptrdiff_t>(first),
                list.begin() + static_cast<std::ptrdiff_t>(used));
    return used;
  };

  // One distance pass: each chunk of particles lists into its own buffer (in particle order), then the
  // counts' prefix sum places the chunks in the compressed rows.
  constexpr std::size_t kChunk = 256;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  if (chunkLists_.size() < chunks) chunkLists_.resize(chunks);
  chunkUsed_.assign(chunks, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const auto& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      std::size_t used = 0;
      for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
        if (!(maskOf(type[i]) & centres)) continue;
        const std::size_t before = used;
        used = listOne(i, chunkLists_[c], used);
        out.offsets[i + 1] = static_cast<std::uint32_t>(used - before);
      }
      chunkUsed_[c] = used;
    }
  });
  for (std::size_t i = 0; i < n; ++i) out.offsets[i + 1] += out.offsets[i];
  out.indices.resize(out.offsets[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 4), [&](const auto& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const std::uint32_t* list = chunkLists_[c].data();
      std::copy(list, list + chunkUsed_[c], out.indices.begin() + out.offsets[c * kChunk]);
    }
  });
}

template class NeighbourGrid<2>;
template class NeighbourGrid<3>;

}  // namespace mpscave::sim
