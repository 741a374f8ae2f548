#include "BlockRasteriser.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mpscave::render::detail {
namespace {

// Block keys: 21 bits per axis, offset so that negative block coordinates sort correctly.
constexpr int kKeyBits = 21;
constexpr std::int64_t kKeyOffset = std::int64_t{1} << (kKeyBits - 1);
constexpr std::uint64_t kKeyMask = (std::uint64_t{1} << kKeyBits) - 1;

int floorDiv(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

std::uint64_t packKey(const Eigen::Vector3i& b) {
  return (static_cast<std::uint64_t>(b.x() + kKeyOffset) << (2 * kKeyBits)) |
         (static_cast<std::uint64_t>(b.y() + kKeyOffset) << kKeyBits) |
         static_cast<std::uint64_t>(b.z() + kKeyOffset);
}

Eigen::Vector3i unpackKey(std::uint64_t k) {
  return {static_cast<int>(static_cast<std::int64_t>((k >> (2 * kKeyBits)) & kKeyMask) - kKeyOffset),
          static_cast<int>(static_cast<std::int64_t>((k >> kKeyBits) & kKeyMask) - kKeyOffset),
          static_cast<int>(static_cast<std::int64_t>(k & kKeyMask) - kKeyOffset)};
}

/// Values of one block (Dim = 3: 8^3 voxels) or one column tile of a planar job (Dim = 2: 8^2 columns).
template <int Dim>
struct Tile {
  static constexpr int kSize = Dim == 3 ? kBlockVoxels : kBlockDim * kBlockDim;
  std::array<float, kSize> a, x, y, z;  // spheres: a = squared distance; smooth: a = weight, x y z = sums
};

template <int Dim>
int tileOffset(int i, int j, int k) {
  if constexpr (Dim == 3) return blockOffset(i, j, k);
  (void)k;
  return (i << kBlockLog2) | j;
}

/// Evaluates the field of all particles in `ranges` on the tile at voxel origin `o`; returns phi per voxel.
/// Works in voxel units relative to the tile; rows along z are evaluated whole (8 lanes, branch-free) so
/// that the compiler vectorises them.
template <int Dim>
void evaluateTile(const RasterJob& job, const std::vector<Eigen::Vector3f>& sorted,
                  const std::vector<std::pair<std::uint32_t, std::uint32_t>>& ranges,
                  const Eigen::Vector3i& o, Tile<Dim>& t, float* phi) {
  const float h = job.voxel, invH = 1.0f / h;
  const bool smooth = job.method == SurfaceMethod::Smooth;
  const float reach = (smooth ? job.searchRadius : job.radius + job.band) * invH;
  const float reach2 = reach * reach;
  const float invR2 = smooth ? 1.0f / (reach * reach) : 0.0f;
  constexpr int kDim = Dim == 3 ? kBlockDim : 1;
  const Eigen::Vector3f base = o.cast<float>();
  if (smooth) {
    t.a.fill(0.0f);
    t.x.fill(0.0f);
    t.y.fill(0.0f);
    t.z.fill(0.0f);
  } else {
    t.a.fill(reach2);
  }
  for (const auto& [begin, end] : ranges) {
    for (std::uint32_t e = begin; e < end; ++e) {
      const Eigen::Vector3f u = sorted[e] - base;
      // Cheap rejection first: most particles of the neighbouring blocks are out of reach of this tile.
      if (u.x() < -reach || u.x() > kBlockDim - 1 + reach || u.y() < -reach || u.y() > kBlockDim - 1 + reach)
        continue;
      const int i0 = std::max(0, static_cast<int>(std::ceil(u.x() - reach)));
      const int i1 = std::min(kBlockDim - 1, static_cast<int>(std::floor(u.x() + reach)));
      const int j0 = std::max(0, static_cast<int>(std::ceil(u.y() - reach)));
      const int j1 = std::min(kBlockDim - 1, static_cast<int>(std::floor(u.y() + reach)));
      if (i0 > i1 || j0 > j1) continue;
      if constexpr (Dim == 3)
        if (u.z() + reach < 0.0f || u.z() - reach > kBlockDim - 1) continue;
      // A row along z as one Eigen array: explicit SIMD (the compiler left the unrolled loop scalar).
      using Row = Eigen::Array<float, kDim, 1>;
      Row dz2;
      if constexpr (Dim == 3)
        dz2 = (Row::LinSpaced(0.0f, static_cast<float>(kDim - 1)) - u.z()).square();
      else
        dz2.setZero();
      for (int i = i0; i <= i1; ++i) {
        const float dx = i - u.x();
        for (int j = j0; j <= j1; ++j) {
          const float dy = j - u.y();
          const float dxy = dx * dx + dy * dy;
          if (dxy >= reach2) continue;
          const int row = tileOffset<Dim>(i, j, 0);
          Eigen::Map<Row> a(&t.a[row]);
          if (smooth) {
            const Row q = (1.0f - (dxy + dz2) * invR2).max(0.0f);
            const Row w = q * q * q;
            a += w;
            Eigen::Map<Row>(&t.x[row]) += w * u.x();
            Eigen::Map<Row>(&t.y[row]) += w * u.y();
            Eigen::Map<Row>(&t.z[row]) += w * u.z();
          } else {
            a = a.min(dxy + dz2);
          }
        }
      }
    }
  }
  for (int i = 0; i < kBlockDim; ++i)
    for (int j = 0; j < kBlockDim; ++j)
      for (int k = 0; k < kDim; ++k) {
        const int off = tileOffset<Dim>(i, j, k);
        float v;
        if (smooth) {
          if (t.a[off] > 0.0f) {
            const float inv = 1.0f / t.a[off];
            const float dx = i - t.x[off] * inv, dy = j - t.y[off] * inv;
            const float dz = Dim == 3 ? k - t.z[off] * inv : 0.0f;
            v = std::sqrt(dx * dx + dy * dy + dz * dz) * h - job.radius;
          } else {
            v = job.band;
          }
        } else {
          v = std::sqrt(t.a[off]) * h - job.radius;
        }
        phi[off] = std::clamp(v, -job.band, job.band);
      }
}

template <int Dim>
bool rasterise(const RasterJob& job, std::vector<VoxelBlock>& out, RasterScratch& s,
               const std::atomic<bool>* cancel) {
  const auto& pts = *job.points;
  const std::size_t n = pts.size();
  const float h = job.voxel;
  auto cancelled = [cancel] { return cancel && cancel->load(std::memory_order_relaxed); };

  // 1. Sort particles by the block that holds them (key, then index: a fixed order).
  auto& order = s.order;
  order.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i) {
                        const Eigen::Vector3f& p = pts[i];
                        const Eigen::Vector3i b(
                            floorDiv(static_cast<int>(std::floor(p.x() / h)), kBlockDim),
                            floorDiv(static_cast<int>(std::floor(p.y() / h)), kBlockDim),
                            Dim == 3 ? floorDiv(static_cast<int>(std::floor(p.z() / h)), kBlockDim) : 0);
                        order[i] = {packKey(b), static_cast<std::uint32_t>(i)};
                      }
                    });
  tbb::parallel_sort(order.begin(), order.end());
  if (cancelled()) return false;

  // Positions in voxel units in block order (contiguous for the tiles); occupied blocks, first entries.
  s.sorted.resize(n);
  const float invH = 1.0f / h;
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t e = r.begin(); e < r.end(); ++e) {
          const Eigen::Vector3f& p = pts[order[e].second];
          s.sorted[e] =
              Dim == 3 ? Eigen::Vector3f(p * invH) : Eigen::Vector3f(p.x() * invH, p.y() * invH, 0.0f);
        }
      });
  s.occupied.clear();
  s.occupiedStart.clear();
  for (std::size_t e = 0; e < n; ++e) {
    if (e == 0 || order[e].first != order[e - 1].first) {
      s.occupied.push_back(order[e].first);
      s.occupiedStart.push_back(static_cast<std::uint32_t>(e));
    }
  }
  s.occupiedStart.push_back(static_cast<std::uint32_t>(n));

  // 2. Blocks within reach of an occupied block.
  const float reach = job.method == SurfaceMethod::Smooth ? job.searchRadius : job.radius + job.band;
  const int nr = static_cast<int>(std::ceil((reach / h + 1.0f) / kBlockDim));
  const int nz = Dim == 3 ? nr : 0;
  s.candidates.clear();
  s.candidates.reserve(s.occupied.size() * (2 * nr + 1) * (2 * nr + 1) * (2 * nz + 1));
  for (std::uint64_t key : s.occupied) {
    const Eigen::Vector3i b = unpackKey(key);
    for (int dx = -nr; dx <= nr; ++dx)
      for (int dy = -nr; dy <= nr; ++dy)
        for (int dz = -nz; dz <= nz; ++dz) s.candidates.push_back(packKey(b + Eigen::Vector3i(dx, dy, dz)));
  }
  tbb::parallel_sort(s.candidates.begin(), s.candidates.end());
  s.candidates.erase(std::unique(s.candidates.begin(), s.candidates.end()), s.candidates.end());
  if (cancelled()) return false;

  // 3. Evaluate every candidate tile in parallel; keep those not entirely outside.
  using T = Tile<Dim>;
  const std::size_t nc = s.candidates.size();
  // Reused between reconstructions: no allocation per frame once the sizes have settled.
  s.tiles.resize(nc * T::kSize);
  s.keep.assign(nc, 0);
  float* const tiles = s.tiles.data();
  std::vector<char>& keep = s.keep;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nc, 4), [&](const tbb::blocked_range<std::size_t>& r) {
    T scratchTile;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges;
    for (std::size_t c = r.begin(); c < r.end(); ++c) {
      if (cancelled()) return;
      const Eigen::Vector3i b = unpackKey(s.candidates[c]);
      ranges.clear();
      for (int dx = -nr; dx <= nr; ++dx)
        for (int dy = -nr; dy <= nr; ++dy)
          for (int dz = -nz; dz <= nz; ++dz) {
            const std::uint64_t key = packKey(b + Eigen::Vector3i(dx, dy, dz));
            const auto it = std::lower_bound(s.occupied.begin(), s.occupied.end(), key);
            if (it == s.occupied.end() || *it != key) continue;
            const std::size_t q = static_cast<std::size_t>(it - s.occupied.begin());
            ranges.emplace_back(s.occupiedStart[q], s.occupiedStart[q + 1]);
          }
      float* phi = tiles + c * T::kSize;
      evaluateTile<Dim>(job, s.sorted, ranges, b * kBlockDim, scratchTile, phi);
      keep[c] = std::any_of(phi, phi + T::kSize, [&](float v) { return v < job.band; });
    }
  });
  if (cancelled()) return false;

  out.clear();
  if constexpr (Dim == 3) {
    for (std::size_t c = 0; c < nc; ++c) {
      if (!keep[c]) continue;
      VoxelBlock block;
      block.origin = unpackKey(s.candidates[c]) * kBlockDim;
      std::copy_n(tiles + c * T::kSize, kBlockVoxels, block.phi.begin());
      out.push_back(block);
    }
  } else {
    // Extrude each column tile over the slab |z| <= slabHalf: phi = max(phi_2d, |z| - slabHalf).
    const int kz0 = floorDiv(static_cast<int>(std::floor((-job.slabHalf - job.band) / h)), kBlockDim);
    const int kz1 = floorDiv(static_cast<int>(std::ceil((job.slabHalf + job.band) / h)), kBlockDim);
    for (std::size_t c = 0; c < nc; ++c) {
      if (!keep[c]) continue;
      const Eigen::Vector3i b = unpackKey(s.candidates[c]);
      for (int bz = kz0; bz <= kz1; ++bz) {
        VoxelBlock block;
        block.origin = Eigen::Vector3i(b.x(), b.y(), bz) * kBlockDim;
        bool any = false;
        for (int i = 0; i < kBlockDim; ++i)
          for (int j = 0; j < kBlockDim; ++j) {
            const float column = tiles[c * T::kSize + tileOffset<2>(i, j, 0)];
            for (int k = 0; k < kBlockDim; ++k) {
              const float zDist = std::abs((block.origin.z() + k) * h) - job.slabHalf;
              const float v = std::clamp(std::max(column, zDist), -job.band, job.band);
              block.phi[blockOffset(i, j, k)] = v;
              any = any || v < job.band;
            }
          }
        if (any) out.push_back(block);
      }
    }
  }
  return true;
}

}  // namespace

BlockIndex::BlockIndex(const std::vector<Eigen::Vector3i>& coordinates) : keys_(coordinates.size()) {
  for (std::size_t b = 0; b < coordinates.size(); ++b)
    keys_[b] = {packKey(coordinates[b]), static_cast<std::uint32_t>(b)};
  std::sort(keys_.begin(), keys_.end());
}

std::int32_t BlockIndex::find(const Eigen::Vector3i& c) const {
  const std::uint64_t key = packKey(c);
  const auto it = std::lower_bound(keys_.begin(), keys_.end(), std::make_pair(key, std::uint32_t{0}));
  return it != keys_.end() && it->first == key ? static_cast<std::int32_t>(it->second) : -1;
}

std::vector<Eigen::Vector3i> blockCoordinates(const std::vector<VoxelBlock>& blocks) {
  std::vector<Eigen::Vector3i> c(blocks.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) c[b] = blocks[b].origin / kBlockDim;
  return c;
}

void smoothBand(std::vector<VoxelBlock>& blocks, int halfWidth, float band, int passes) {
  const std::size_t n = blocks.size();
  // The six face neighbours of every block (-1: none, all outside).
  const std::vector<Eigen::Vector3i> coords = blockCoordinates(blocks);
  const BlockIndex index(coords);
  std::vector<std::array<std::int32_t, 6>> around(n);
  for (std::size_t b = 0; b < n; ++b)
    for (int f = 0; f < 6; ++f) {
      Eigen::Vector3i c = coords[b];
      c[f / 2] += f % 2 ? 1 : -1;
      around[b][f] = index.find(c);
    }

  // (1) Inside masks as 64 rows of 8 bits per block: row (x << 3) | y, bit z (blockOffset's order),
  // eroded by one face step per pass.
  using Mask = std::array<std::uint8_t, kBlockDim * kBlockDim>;
  std::vector<Mask> mask(n), next(n);
  for (std::size_t b = 0; b < n; ++b)
    for (int row = 0; row < kBlockDim * kBlockDim; ++row) {
      unsigned bits = 0;
      for (int z = 0; z < kBlockDim; ++z)
        bits |= static_cast<unsigned>(blocks[b].phi[row * kBlockDim + z] < 0.0f) << z;
      mask[b][row] = static_cast<std::uint8_t>(bits);
    }
  const Mask none{};
  for (int pass = 0; pass < halfWidth; ++pass) {
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t b) {
      const Mask& m = mask[b];
      const auto side = [&](int f) -> const Mask& { return around[b][f] < 0 ? none : mask[around[b][f]]; };
      const Mask &xm = side(0), &xp = side(1), &ym = side(2), &yp = side(3), &zm = side(4), &zp = side(5);
      for (int x = 0; x < kBlockDim; ++x)
        for (int y = 0; y < kBlockDim; ++y) {
          const int row = (x << kBlockLog2) | y;
          const unsigned r = m[row];
          const unsigned below = (r << 1) | (zm[row] >> (kBlockDim - 1));
          const unsigned above = (r >> 1) | ((zp[row] & 1u) << (kBlockDim - 1));
          const unsigned left = x > 0 ? m[row - kBlockDim] : xm[row + (kBlockDim - 1) * kBlockDim];
          const unsigned right =
              x < kBlockDim - 1 ? m[row + kBlockDim] : xp[row - (kBlockDim - 1) * kBlockDim];
          const unsigned front = y > 0 ? m[row - 1] : ym[row + kBlockDim - 1];
          const unsigned back = y < kBlockDim - 1 ? m[row + 1] : yp[row - (kBlockDim - 1)];
          next[b][row] = static_cast<std::uint8_t>(r & below & above & left & right & front & back);
        }
    });
    mask.swap(next);
  }
  for (std::size_t b = 0; b < n; ++b)
    for (int row = 0; row < kBlockDim * kBlockDim; ++row)
      for (int z = 0; z < kBlockDim; ++z)
        if ((mask[b][row] >> z) & 1u) blocks[b].phi[row * kBlockDim + z] = -band;

  // (2) Smoothing: every band voxel becomes the mean of its six face neighbours (a missing block: +band).
  std::vector<std::array<float, kBlockVoxels>> smoothed(n);
  for (int pass = 0; pass < passes; ++pass) {
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t b) {
      const auto& phi = blocks[b].phi;
      auto value = [&](int x, int y, int z) {
        int f = -1;
        if (x < 0)
          f = 0, x += kBlockDim;
        else if (x >= kBlockDim)
          f = 1, x -= kBlockDim;
        else if (y < 0)
          f = 2, y += kBlockDim;
        else if (y >= kBlockDim)
          f = 3, y -= kBlockDim;
        else if (z < 0)
          f = 4, z += kBlockDim;
        else if (z >= kBlockDim)
          f = 5, z -= kBlockDim;
        if (f < 0) return phi[blockOffset(x, y, z)];
        return around[b][f] < 0 ? band : blocks[around[b][f]].phi[blockOffset(x, y, z)];
      };
      auto& out = smoothed[b];
      for (int x = 0; x < kBlockDim; ++x)
        for (int y = 0; y < kBlockDim; ++y)
          for (int z = 0; z < kBlockDim; ++z) {
            const float v = phi[blockOffset(x, y, z)];
            out[blockOffset(x, y, z)] = std::abs(v) < band
                                            ? (value(x - 1, y, z) + value(x + 1, y, z) + value(x, y - 1, z) +
                                               value(x, y + 1, z) + value(x, y, z - 1) + value(x, y, z + 1)) /
                                                  6.0f
                                            : v;
          }
    });
    for (std::size_t b = 0; b < n; ++b) blocks[b].phi = smoothed[b];
  }
}

void cutSlab(std::vector<VoxelBlock>& blocks, float voxel, float band, float slabHalf) {
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t b) {
    auto& phi = blocks[b].phi;
    for (int k = 0; k < kBlockDim; ++k) {
      const float face = std::abs((blocks[b].origin.z() + k) * voxel) - slabHalf;
      for (int row = 0; row < kBlockDim * kBlockDim; ++row) {
        float& v = phi[row * kBlockDim + k];
        v = std::min(band, std::max(v, face));
      }
    }
  });
  blocks.erase(std::remove_if(blocks.begin(), blocks.end(),
                              [band](const VoxelBlock& block) {
                                return std::all_of(block.phi.begin(), block.phi.end(),
                                                   [band](float v) { return v >= band; });
                              }),
               blocks.end());
}

bool rasteriseBlocks(const RasterJob& job, std::vector<VoxelBlock>& out, RasterScratch& scratch,
                     const std::atomic<bool>* cancel) {
  out.clear();
  if (job.points->empty()) return !(cancel && cancel->load());
  return job.planar ? rasterise<2>(job, out, scratch, cancel) : rasterise<3>(job, out, scratch, cancel);
}

}  // namespace mpscave::render::detail
