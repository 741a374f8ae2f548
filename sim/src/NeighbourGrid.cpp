#include "mpscave/sim/NeighbourGrid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define MPSCAVE_AVX2_SCAN 1
#endif

namespace mpscave::sim {

namespace {
constexpr std::int64_t kDilationWidth = 256;  // neighbouring lines swept together by one task

/// The lists' offsets are 32-bit: more entries than they index must stop the run, not wrap around.
void checkListEntries(std::uint64_t entries) {
  if (entries > std::numeric_limits<std::uint32_t>::max())
    throw NeighbourListOverflow(
        "neighbour lists: " + std::to_string(entries) +
        " entries, more than their 32-bit offsets index (fewer particles or shorter radii)");
}

#ifdef MPSCAVE_AVX2_SCAN
/// For each 8-bit mask, the lanes that are set, in order (then zeros): the permutation that packs the
/// candidates that passed to the front of a vector.
struct PackTable {
  alignas(32) std::array<std::array<std::int32_t, 8>, 256> lanes{};
  PackTable() {
    for (int m = 0; m < 256; ++m) {
      int k = 0;
      for (int l = 0; l < 8; ++l)
        if (m & (1 << l)) lanes[static_cast<std::size_t>(m)][static_cast<std::size_t>(k++)] = l;
    }
  }
};
const PackTable kPack;

/// Settles a candidate whose single-precision distance lies too close to the radius to decide (exactly as
/// the scalar scan does).
using ExactTest = bool (*)(const void* context, std::uint32_t k);

/// The candidates k in the cell rows [begin[r], end[r]), r < rows, closer to the centre c than the
/// radius, written to `out` in increasing order within each row (room for the rows' lengths + 8 entries);
/// returns how many. Eight candidates at a time in single precision (coordinates relative to the grid's
/// corner, in `p[0..Dim)`): below `lo2` a candidate is certainly inside, at or above `hi2` certainly
/// outside (the bounds take the rounding of the coordinates and of the sum), and in between `exact`
/// decides in double precision. `self` is never written.
template <int Dim>
__attribute__((target("avx2"))) std::uint32_t scanRowsAvx2(const float* const* p, const float* c, float lo2,
                                                           float hi2, const std::uint32_t* begin,
                                                           const std::uint32_t* end, int rows,
                                                           std::uint32_t self, std::uint32_t* out,
                                                           ExactTest exact, const void* context) {
  const __m256 low = _mm256_set1_ps(lo2), high = _mm256_set1_ps(hi2);
  __m256 centre[Dim];
  for (int a = 0; a < Dim; ++a) centre[a] = _mm256_set1_ps(c[a]);
  const __m256i ramp = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  std::uint32_t used = 0;
  for (int r = 0; r < rows; ++r) {
    const std::uint32_t e = end[r];
    for (std::uint32_t k = begin[r]; k < e; k += 8) {
      __m256 d2 = _mm256_setzero_ps();
      for (int a = 0; a < Dim; ++a) {
        const __m256 d = _mm256_sub_ps(_mm256_loadu_ps(p[a] + k), centre[a]);
        d2 = _mm256_add_ps(d2, _mm256_mul_ps(d, d));
      }
      const unsigned valid = e - k >= 8 ? 0xffu : (1u << (e - k)) - 1u;
      unsigned inside = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(d2, low, _CMP_LT_OQ))) & valid;
      unsigned unsure =
          static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(d2, high, _CMP_LT_OQ))) & valid & ~inside;
      while (unsure) {  // rare: a candidate within a few millionths of the radius
        const unsigned lane = static_cast<unsigned>(__builtin_ctz(unsure));
        if (exact(context, k + lane)) inside |= 1u << lane;
        unsure &= unsure - 1;
      }
      if (self - k < 8) inside &= ~(1u << (self - k));
      const __m256i order = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPack.lanes[inside].data()));
      const __m256i index = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), ramp);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + used), _mm256_permutevar8x32_epi32(index, order));
      used += static_cast<std::uint32_t>(__builtin_popcount(inside));
    }
  }
  return used;
}

bool haveAvx2() {
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
}
#endif
}  // namespace

const char* neighbourScanDescription() {
#ifdef MPSCAVE_AVX2_SCAN
  if (haveAvx2()) return "eight at a time (AVX2)";
#endif
  return "one at a time";
}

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
  stride_[0] = 1;
  if constexpr (Dim == 2) {
    stride_[1] = dims_[0];
  } else {
    slowAxis_ = dims_[1] > dims_[2] ? 1 : 2;
    middleAxis_ = 3 - slowAxis_;
    stride_[middleAxis_] = dims_[0];
    stride_[slowAxis_] = dims_[0] * dims_[middleAxis_];
  }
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
  for (int a = 0; a < Dim; ++a) {
    const auto c = static_cast<std::int64_t>((x[a] - lower_[a]) / cellSize_);
    assert(c >= 0 && c < dims_[a] && "NeighbourGrid::cellOf: position outside the grid");
    cell += c * stride_[a];
  }
  return cell;
}

template <int Dim>
void NeighbourGrid<Dim>::bin(const std::vector<Vec>& x) {
  cellOfParticle_.resize(x.size());
  // Counted over the cells from the first to the last that hold a particle only (cellBegin): the water
  // and its walls fill a tenth of the 2D dam break's domain, which is 2 m tall for the splashes.
  using Range = std::pair<std::int64_t, std::int64_t>;
  const auto [first, last] = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, x.size(), 4096), Range{std::numeric_limits<std::int64_t>::max(), -1},
      [&](const auto& range, Range r) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const std::int64_t c = cellOfParticle_[i] = cellOf(x[i]);
          r = {std::min(r.first, c), std::max(r.second, c)};
        }
        return r;
      },
      [](Range a, Range b) {
        return Range{std::min(a.first, b.first), std::max(a.second, b.second)};
      });
  cellBase_ = last >= 0 ? first : 0;
  cellStart_.assign(static_cast<std::size_t>(last >= 0 ? last - first + 2 : 1), 0);
  for (std::int64_t c : cellOfParticle_) ++cellStart_[static_cast<std::size_t>(c - cellBase_) + 1];
  for (std::size_t c = 1; c < cellStart_.size(); ++c) cellStart_[c] += cellStart_[c - 1];
}

template <int Dim>
void NeighbourGrid<Dim>::orderByCell(std::vector<std::uint32_t>& order) {
  // Counting sort of the binned particles by cell (stable).
  next_.assign(cellStart_.begin(), cellStart_.end() - 1);
  order.resize(cellOfParticle_.size());
  for (std::size_t i = 0; i < cellOfParticle_.size(); ++i)
    order[next_[static_cast<std::size_t>(cellOfParticle_[i] - cellBase_)]++] = static_cast<std::uint32_t>(i);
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
  // Particles out of cell order (moved since they were sorted: lists at the previous positions) are
  // reached through a cell-ordered index, and each list is sorted after.
  indirect_ = !sorted && !std::is_sorted(cellOfParticle_.begin(), cellOfParticle_.end());
  if (indirect_) orderByCell(inCellOrder_);
  listInBins(x, type, centres, radius, 0.0, out, nearFluidOnly);
}

template <int Dim>
void NeighbourGrid<Dim>::relist(const std::vector<Vec>& x, const std::vector<ParticleType>& type,
                                TypeMask centres, double radius, NeighbourLists& out, TypeMask nearFluidOnly,
                                double moved) {
  assert(cellOfParticle_.size() == x.size() && "NeighbourGrid::relist: without a buildLists before");
  listInBins(x, type, centres, radius, moved, out, nearFluidOnly);
}

template <int Dim>
auto NeighbourGrid<Dim>::lister(const std::vector<Vec>& x, const std::vector<ParticleType>& type,
                                double radius, double moved, TypeMask nearFluidOnly) {
  const double r2 = radius * radius;
  const int reach = static_cast<int>(std::ceil((radius + moved) / cellSize_));
  const std::size_t n = x.size();
  const bool indirect = indirect_;

  // Particles in cell order are scanned eight at a time in single precision where the processor can
  // (AVX2), with the few candidates within rounding of the radius settled in double precision: the same
  // lists as the scalar scan, bit for bit.
#ifdef MPSCAVE_AVX2_SCAN
  // Up to kVectorRows cell rows a particle (the simulation's cells of half the radius give 25 in 3D).
  constexpr int kVectorRows = 64;
  const bool vector =
      vectorScan_ && !indirect && haveAvx2() && std::pow(2 * reach + 1, Dim - 1) <= kVectorRows;
  float lo2 = 0.0f, hi2 = 0.0f;
  struct Exact {
    const std::vector<Vec>* x;
    Vec centre;
    double r2;
  };
  if (vector) {
    constexpr std::size_t kPad = 8;  // a row's last load of eight may reach past the last particle
    for (int a = 0; a < Dim; ++a) scan_[a].resize(n + kPad, 0.0f);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i)
        for (int a = 0; a < Dim; ++a) scan_[a][i] = static_cast<float>(x[i][a] - lower_[a]);
    });
    // Each coordinate is off by at most half a unit in the last place of the grid's extent (2^-24 of it),
    // a difference by twice that plus its own rounding, the sum of squares by a few units of 2^-24 of
    // itself: 2^-20 of the extent and of the radius bounds them all, with room.
    double extent = 0.0;
    for (int a = 0; a < Dim; ++a) extent = std::max(extent, static_cast<double>(dims_[a]) * cellSize_);
    const double margin = std::ldexp(extent + radius, -20);
    lo2 = static_cast<float>(radius > margin ? (radius - margin) * (radius - margin) : 0.0);
    hi2 = static_cast<float>((radius + margin) * (radius + margin));
  }
#endif

  // Lists the particles within the radius of particle i into `list` from index `used` on, cell row by cell
  // row (growing it as needed); returns the new end. Each candidate is written and the end advanced by
  // the comparison's result, without a branch: about a quarter pass, too unpredictable to branch on.
  return [this, &x, &type, nearFluidOnly, r2, reach, indirect
#ifdef MPSCAVE_AVX2_SCAN
          ,
          vector, lo2, hi2
#endif
  ](std::size_t i, std::vector<std::uint32_t>& list, std::size_t used) {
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
    // Rows along axis 0 are contiguous in cell order: scan each row's cell range in one sweep, the rows
    // in increasing cell order (the slow axis outside), so that the list comes out in index order.
    auto forEachRow = [&](auto&& visit) {
      if constexpr (Dim == 2) {
        for (std::int64_t cy = lo[1]; cy <= hi[1]; ++cy) visit(cy * stride_[1]);
      } else {
        for (std::int64_t s = lo[slowAxis_]; s <= hi[slowAxis_]; ++s)
          for (std::int64_t m = lo[middleAxis_]; m <= hi[middleAxis_]; ++m)
            visit(s * stride_[slowAxis_] + m * stride_[middleAxis_]);
      }
    };
#ifdef MPSCAVE_AVX2_SCAN
    if (vector) {
      const float* planes[Dim];
      float centre[Dim];
      for (int a = 0; a < Dim; ++a) {
        planes[a] = scan_[a].data();
        centre[a] = scan_[a][i];
      }
      const Exact exact{&x, xi, r2};
      const ExactTest exactTest = [](const void* context, std::uint32_t k) {
        const auto& c = *static_cast<const Exact*>(context);
        return ((*c.x)[k] - c.centre).squaredNorm() < c.r2;
      };
      std::uint32_t begin[kVectorRows], end[kVectorRows];
      int rows = 0;
      std::uint32_t length = 0;
      auto add = [&](std::int64_t base) {
        begin[rows] = cellBegin(base + lo[0]);
        end[rows] = cellBegin(base + hi[0] + 1);
        length += end[rows] - begin[rows];
        ++rows;
      };
      forEachRow(add);
      if (list.size() < used + length + 8) list.resize(2 * (used + length + 8));
      return used + scanRowsAvx2<Dim>(planes, centre, lo2, hi2, begin, end, rows, self, list.data() + used,
                                      exactTest, &exact);
    }
#endif
    auto row = [&](std::int64_t base) {
      const std::uint32_t b = cellBegin(base + lo[0]);
      const std::uint32_t e = cellBegin(base + hi[0] + 1);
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
    forEachRow(row);
    if (indirect)
      std::sort(list.begin() + static_cast<std::ptrdiff_t>(first),
                list.begin() + static_cast<std::ptrdiff_t>(used));
    return used;
  };
}

template <int Dim>
void NeighbourGrid<Dim>::listInBins(const std::vector<Vec>& x, const std::vector<ParticleType>& type,
                                    TypeMask centres, double radius, double moved, NeighbourLists& out,
                                    TypeMask nearFluidOnly) {
  // A particle's bin is where it was up to `moved` ago: a pair closer than the radius now lies in bins
  // within radius + moved of each other.
  const double reachRadius = radius + moved;
  if (nearFluidOnly) {
    // Cells within a list radius of a cell holding fluid: every particle with fluid in its list. A
    // separable dilation, one sweep per axis, over the box of the fluid cells grown by that reach only:
    // the rest of the grid (the air of a tall domain, dry solids) stays unmarked without being swept.
    const auto cells = static_cast<std::size_t>(dims_.prod());
    cellHasFluid_.assign(cells, 0);
    dilated_.assign(cells, 0);
    const std::int64_t grow = static_cast<std::int64_t>(std::ceil(reachRadius / cellSize_));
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
        stride[a] = stride_[a];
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

  const std::size_t n = x.size();
  out.offsets.assign(n + 1, 0);
  const auto listOne = lister(x, type, radius, moved, nearFluidOnly);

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
  checkListEntries(std::accumulate(chunkUsed_.begin(), chunkUsed_.end(), std::uint64_t{0}));
  for (std::size_t i = 0; i < n; ++i) out.offsets[i + 1] += out.offsets[i];
  out.indices.resize(out.offsets[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 4), [&](const auto& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const std::uint32_t* list = chunkLists_[c].data();
      std::copy(list, list + chunkUsed_[c], out.indices.begin() + out.offsets[c * kChunk]);
    }
  });
}

template <int Dim>
std::size_t NeighbourGrid<Dim>::repair(const std::vector<Vec>& x, const std::vector<ParticleType>& type,
                                       TypeMask centres, double radius, NeighbourLists& out, double moved,
                                       const std::vector<std::uint32_t>& movers) {
  assert(cellOfParticle_.size() == x.size() && "NeighbourGrid::repair: without a buildLists before");
  const std::size_t n = x.size();
  // Every particle listed here has a mover within the radius: none is left without a list for want of
  // fluid (movers are the simulation's fluid), so the near-fluid test is not needed.
  const auto listOne = lister(x, type, radius, moved, 0);
  // The movers' lists, then every list centre in them (within the radius of a mover now) that is not a
  // mover itself, in index order.
  std::vector<std::uint32_t>& moverLists = moverLists_;
  redoLength_.assign(n, kKept);
  std::size_t used = 0;
  for (std::uint32_t i : movers) {
    const std::size_t before = used;
    used = listOne(i, moverLists, used);
    redoLength_[i] = static_cast<std::uint32_t>(used - before);
  }
  near_.clear();
  for (std::size_t e = 0; e < used; ++e) {
    const std::uint32_t j = moverLists[e];
    if (redoLength_[j] == kKept && (maskOf(type[j]) & centres)) {
      redoLength_[j] = kPending;
      near_.push_back(j);
    }
  }
  std::sort(near_.begin(), near_.end());
  // Their lists in chunks of their own, in parallel.
  constexpr std::size_t kChunk = 64;
  const std::size_t chunks = (near_.size() + kChunk - 1) / kChunk;
  if (chunkLists_.size() < chunks + 1) chunkLists_.resize(chunks + 1);
  chunkUsed_.assign(chunks + 1, 0);
  chunkUsed_[0] = used;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const auto& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      std::size_t end = 0;
      for (std::size_t k = c * kChunk; k < std::min(near_.size(), (c + 1) * kChunk); ++k) {
        const std::size_t before = end;
        end = listOne(near_[k], chunkLists_[c + 1], end);
        redoLength_[near_[k]] = static_cast<std::uint32_t>(end - before);
      }
      chunkUsed_[c + 1] = end;
    }
  });
  // Where each new list lies: the movers' in the first buffer in their order, the others' by chunk.
  redoFrom_.assign(n, nullptr);
  {
    const std::uint32_t* at = moverLists.data();
    for (std::uint32_t i : movers) {
      redoFrom_[i] = at;
      at += redoLength_[i];
    }
    for (std::size_t c = 0; c < chunks; ++c) {
      at = chunkLists_[c + 1].data();
      for (std::size_t k = c * kChunk; k < std::min(near_.size(), (c + 1) * kChunk); ++k) {
        redoFrom_[near_[k]] = at;
        at += redoLength_[near_[k]];
      }
    }
  }
  // The new rows: kept lists copied from the old ones, new lists from the buffers.
  kept_.offsets.swap(out.offsets);
  kept_.indices.swap(out.indices);
  out.offsets.resize(n + 1);
  out.offsets[0] = 0;
  // A bound (the old lists whole, and the new): within a few per cent of the limit it stops a run early.
  checkListEntries(std::uint64_t{kept_.offsets[n]} + used +
                   std::accumulate(chunkUsed_.begin() + 1, chunkUsed_.end(), std::uint64_t{0}));
  for (std::size_t i = 0; i < n; ++i)
    out.offsets[i + 1] =
        out.offsets[i] + (redoLength_[i] == kKept ? kept_.offsets[i + 1] - kept_.offsets[i] : redoLength_[i]);
  out.indices.resize(out.offsets[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::uint32_t* from = redoFrom_[i] ? redoFrom_[i] : kept_.indices.data() + kept_.offsets[i];
      std::copy(from, from + (out.offsets[i + 1] - out.offsets[i]), out.indices.begin() + out.offsets[i]);
    }
  });
  return movers.size() + near_.size();
}

template class NeighbourGrid<2>;
template class NeighbourGrid<3>;

}  // namespace mpscave::sim
