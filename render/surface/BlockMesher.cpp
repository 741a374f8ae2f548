// The project's own mesher on the rasteriser's blocks (no OpenVDB here): dual contouring with one vertex per
// surface patch of each voxel cell, the vertices volumeToMesh places at adaptivity 0, without assembling a
// grid and its trees first.
//
// Cells are numbered by their lowest voxel, and grouped by the block holding that voxel ("cell blocks").
// Pass 1 (parallel over cell blocks): the cell block's voxels and a one-to-two voxel rim from the blocks
// around are copied into a dense array; every cell with both signs among its corners gets its patches,
// their vertices and normals. Pass 2 (parallel): one quad per crossed voxel edge, the edge belonging to
// the cell of its lower voxel.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "BlockRasteriser.hpp"

namespace mpscave::render::detail {

namespace {

// A cube's corners: c = dx | dy << 1 | dz << 2. Its edges: a * 4 + du + 2 dw, the edge along axis a at
// offset du on axis u = (a + 1) % 3 and dw on axis w = (a + 2) % 3.
constexpr int corner(int a, int along, int du, int dw) {
  return (along << a) | (du << ((a + 1) % 3)) | (dw << ((a + 2) % 3));
}
constexpr int edge(int a, int du, int dw) {
  return a * 4 + du + 2 * dw;
}

struct CubeTables {
  std::array<std::array<int, 2>, 12> edgeCorners{};  // from (lower) and to (upper) corner
  // Faces f = 2 axis + side, their corners p0..p3 and edges e0..e3 in cyclic order, e_i between p_i and
  // p_(i+1): with g = (axis + 1) % 3 and h = (axis + 2) % 3, p0 = (g 0, h 0), p1 = (1, 0), p2 = (1, 1),
  // p3 = (0, 1).
  std::array<std::array<int, 4>, 6> faceCorners{}, faceEdges{};
};

constexpr CubeTables makeTables() {
  CubeTables t;
  for (int a = 0; a < 3; ++a)
    for (int du = 0; du < 2; ++du)
      for (int dw = 0; dw < 2; ++dw)
        t.edgeCorners[edge(a, du, dw)] = {corner(a, 0, du, dw), corner(a, 1, du, dw)};
  for (int axis = 0; axis < 3; ++axis)
    for (int s = 0; s < 2; ++s) {
      const int f = 2 * axis + s, g = (axis + 1) % 3, h = (axis + 2) % 3;
      const int gv[4] = {0, 1, 1, 0}, hv[4] = {0, 0, 1, 1};
      for (int i = 0; i < 4; ++i) t.faceCorners[f][i] = (s << axis) | (gv[i] << g) | (hv[i] << h);
      // Along g (its u is h, its w the face's axis) and along h (its u is the axis, its w is g).
      t.faceEdges[f] = {edge(g, 0, s), edge(h, s, 1), edge(g, 1, s), edge(h, s, 0)};
    }
  return t;
}
constexpr CubeTables kCube = makeTables();

/// The cell block's voxels -1..9 on each axis: its cells' corners (0..8) and the gradients' stencils.
constexpr int kPad = kBlockDim + 3;
struct Padded {
  std::array<float, kPad * kPad * kPad> v;
  static int at(int x, int y, int z) { return ((x + 1) * kPad + (y + 1)) * kPad + (z + 1); }
  float operator()(int x, int y, int z) const { return v[at(x, y, z)]; }
};

/// Copies the values around cell block `c` from the blocks (a missing block: all +band).
void fill(Padded& p, const Eigen::Vector3i& c, const std::vector<VoxelBlock>& blocks, const BlockIndex& index,
          float band) {
  // Per axis, the three source ranges: voxel -1 from the block below, 0..7 from the block, 8..9 above.
  const int from[3] = {-1, 0, kBlockDim}, to[3] = {0, kBlockDim, kBlockDim + 2};
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const std::int32_t b = index.find(c + Eigen::Vector3i(dx, dy, dz));
        for (int x = from[dx + 1]; x < to[dx + 1]; ++x)
          for (int y = from[dy + 1]; y < to[dy + 1]; ++y) {
            float* row = &p.v[Padded::at(x, y, from[dz + 1])];
            const int n = to[dz + 1] - from[dz + 1];
            if (b < 0) {
              std::fill_n(row, n, band);
            } else {
              const float* src = &blocks[b].phi[blockOffset(x - dx * kBlockDim, y - dy * kBlockDim,
                                                            from[dz + 1] - dz * kBlockDim)];
              std::copy_n(src, n, row);
            }
          }
      }
}

/// The patches of a cell with corner values `phi` and inside bits `config` (phi < 0): the group (0..3) of
/// each crossed edge, 2 bits per edge; returns the number of groups.
int patches(const float phi[8], unsigned config, std::uint32_t& groups) {
  int parent[12];
  for (int e = 0; e < 12; ++e) parent[e] = e;
  auto root = [&](int e) {
    while (parent[e] != e) e = parent[e] = parent[parent[e]];
    return e;
  };
  auto join = [&](int a, int b) { parent[root(a)] = root(b); };
  auto inside = [config](int c) { return (config >> c) & 1u; };
  auto crossed = [&](int e) { return inside(kCube.edgeCorners[e][0]) != inside(kCube.edgeCorners[e][1]); };
  for (int f = 0; f < 6; ++f) {
    const auto& pc = kCube.faceCorners[f];
    const auto& fe = kCube.faceEdges[f];
    int cut[4], n = 0;
    for (int i = 0; i < 4; ++i)
      if (crossed(fe[i])) cut[n++] = i;
    if (n == 2) {
      join(fe[cut[0]], fe[cut[1]]);
    } else if (n == 4) {
      // p0 and p2 on one side, p1 and p3 on the other. The bilinear interpolant's saddle decides which
      // pair is joined through the face; the curves cut off the corners of the other pair.
      const float a = phi[pc[0]], b = phi[pc[1]], c = phi[pc[2]], d = phi[pc[3]];
      const bool insideJoined = (a * c - b * d) / (a + c - b - d) < 0.0f;
      const bool cutP0 = inside(pc[0]) != insideJoined;
      if (cutP0) {  // around p0 (e3, e0) and p2 (e1, e2)
        join(fe[3], fe[0]);
        join(fe[1], fe[2]);
      } else {  // around p1 (e0, e1) and p3 (e2, e3)
        join(fe[0], fe[1]);
        join(fe[2], fe[3]);
      }
    }
  }
  int count = 0, label[12];
  groups = 0;
  for (int e = 0; e < 12; ++e) label[e] = -1;
  for (int e = 0; e < 12; ++e) {
    if (!crossed(e)) continue;
    const int r = root(e);
    if (label[r] < 0) label[r] = count++;
    groups |= static_cast<std::uint32_t>(label[r]) << (2 * e);
  }
  return count;
}

/// The gradient (up to the voxel size) at point c + f of the padded values: the trilinear interpolant of
/// the central differences at the 8 voxels of cell c (as gradientAt in SurfaceReconstructor.cpp).
Eigen::Vector3f gradient(const Padded& p, const Eigen::Vector3i& c, const Eigen::Vector3f& f) {
  Eigen::Vector3f g = Eigen::Vector3f::Zero();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) {
        const float w = (i ? f.x() : 1 - f.x()) * (j ? f.y() : 1 - f.y()) * (k ? f.z() : 1 - f.z());
        const int x = c.x() + i, y = c.y() + j, z = c.z() + k;
        g += w * Eigen::Vector3f(p(x + 1, y, z) - p(x - 1, y, z), p(x, y + 1, z) - p(x, y - 1, z),
                                 p(x, y, z + 1) - p(x, y, z - 1));
      }
  return g;
}

}  // namespace

bool meshBlocks(const std::vector<VoxelBlock>& blocks, float voxel, float band, TriangleMesh& mesh,
                MeshScratch& scratch, const std::atomic<bool>* cancel) {
  auto cancelled = [cancel] { return cancel && cancel->load(std::memory_order_relaxed); };
  mesh = TriangleMesh{};
  const std::vector<Eigen::Vector3i> coords = blockCoordinates(blocks);
  const BlockIndex index(coords);

  // Cells with an inside corner: those of every block with an inside voxel, and of the blocks below it
  // whose cells reach into it (a voxel on the block's lower faces), which may be missing (all outside).
  std::vector<char> allInside(blocks.size());
  std::vector<Eigen::Vector3i> cellCoords;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    unsigned reach = 0;  // bit d set: the block at coordinate - d holds a cell with a corner here
    bool all = true;
    for (int i = 0; i < kBlockVoxels; ++i) {
      if (!(blocks[b].phi[i] < 0.0f)) {
        all = false;
        continue;
      }
      const int x = i >> (2 * kBlockLog2), y = (i >> kBlockLog2) & (kBlockDim - 1), z = i & (kBlockDim - 1);
      const unsigned low = (x == 0) | (y == 0) << 1 | (z == 0) << 2;
      for (unsigned d = 0; d < 8; ++d)
        if ((d & low) == d) reach |= 1u << d;
    }
    allInside[b] = all;
    for (unsigned d = 0; d < 8; ++d)
      if ((reach >> d) & 1u)
        cellCoords.push_back(coords[b] - Eigen::Vector3i(d & 1, (d >> 1) & 1, (d >> 2) & 1));
  }
  std::sort(cellCoords.begin(), cellCoords.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  cellCoords.erase(std::unique(cellCoords.begin(), cellCoords.end()), cellCoords.end());
  const std::size_t n = cellCoords.size();
  const BlockIndex cellIndex(cellCoords);
  auto& cells = scratch.cells;
  cells.resize(n);
  if (cancelled()) return false;

  // Pass 1: patches, vertices and normals of every cell.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4), [&](const tbb::blocked_range<std::size_t>& r) {
    Padded p;
    for (std::size_t cb = r.begin(); cb < r.end(); ++cb) {
      if (cancelled()) return;
      auto& cell = cells[cb];
      const Eigen::Vector3i& coordinate = cellCoords[cb];
      cell.positions.clear();
      cell.normals.clear();
      cell.config.fill(0);
      bool deep = true;  // the eight blocks its cells touch all entirely inside: no surface
      for (unsigned d = 0; d < 8; ++d) {
        const Eigen::Vector3i off(d & 1, (d >> 1) & 1, (d >> 2) & 1);
        cell.below[d] = d == 0 ? static_cast<std::int32_t>(cb) : cellIndex.find(coordinate - off);
        const std::int32_t b = index.find(coordinate + off);
        deep = deep && b >= 0 && allInside[b];
      }
      if (deep) continue;
      fill(p, coordinate, blocks, index, band);
      const Eigen::Vector3f origin = (coordinate * kBlockDim).cast<float>();
      // Inside bits of the corners 0..8 along z of every row (x, y): the cells with both signs among
      // their corners found from four rows at once.
      std::uint16_t rows[kBlockDim + 1][kBlockDim + 1];
      for (int x = 0; x <= kBlockDim; ++x)
        for (int y = 0; y <= kBlockDim; ++y) {
          unsigned bits = 0;
          for (int z = 0; z <= kBlockDim; ++z) bits |= static_cast<unsigned>(p(x, y, z) < 0.0f) << z;
          rows[x][y] = static_cast<std::uint16_t>(bits);
        }
      for (int x = 0; x < kBlockDim; ++x)
        for (int y = 0; y < kBlockDim; ++y) {
          const unsigned any = rows[x][y] | rows[x + 1][y] | rows[x][y + 1] | rows[x + 1][y + 1];
          const unsigned all = rows[x][y] & rows[x + 1][y] & rows[x][y + 1] & rows[x + 1][y + 1];
          unsigned surface = ((any | any >> 1) & ~(all & all >> 1)) & ((1u << kBlockDim) - 1);
          for (; surface; surface &= surface - 1) {
            const int z = __builtin_ctz(surface);
            float phi[8];
            unsigned config = 0;
            for (int c = 0; c < 8; ++c) {
              phi[c] = p(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1));
              config |= static_cast<unsigned>(phi[c] < 0.0f) << c;
            }
            const int o = blockOffset(x, y, z);
            cell.config[o] = static_cast<std::uint8_t>(config);
            cell.first[o] = static_cast<std::uint32_t>(cell.positions.size());
            std::uint32_t groups;
            const int count = patches(phi, config, groups);
            cell.groups[o] = groups;
            Eigen::Vector3f sum[4] = {Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero(),
                                      Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()};
            int crossings[4] = {0, 0, 0, 0};
            for (int e = 0; e < 12; ++e) {
              const int c0 = kCube.edgeCorners[e][0], c1 = kCube.edgeCorners[e][1];
              if (((config >> c0) & 1u) == ((config >> c1) & 1u)) continue;
              const int g = static_cast<int>((groups >> (2 * e)) & 3u);
              Eigen::Vector3f q(c0 & 1, (c0 >> 1) & 1, (c0 >> 2) & 1);
              q[e / 4] = phi[c0] / (phi[c0] - phi[c1]);
              sum[g] += q;
              ++crossings[g];
            }
            const Eigen::Vector3i c(x, y, z);
            for (int g = 0; g < count; ++g) {
              const Eigen::Vector3f f = sum[g] / static_cast<float>(crossings[g]);
              cell.positions.push_back((origin + c.cast<float>() + f) * voxel);
              const Eigen::Vector3f grad = gradient(p, c, f);
              const float len = grad.norm();
              cell.normals.push_back(len > 0.0f ? Eigen::Vector3f(grad / len) : Eigen::Vector3f(0, 0, 1));
            }
          }
        }
    }
  });
  if (cancelled()) return false;
  std::uint32_t vertices = 0;
  for (auto& cell : cells) {
    cell.vertexBase = vertices;
    vertices += static_cast<std::uint32_t>(cell.positions.size());
  }

  // Pass 2: a quad per crossed edge, from the edge's lower voxel c along a, joining the cells c, c - e_u,
  // c - e_u - e_w and c - e_w (u = a + 1, w = a + 2): counter-clockwise around +a.
  struct Vertex {
    std::uint32_t index;
    const Eigen::Vector3f* position;
  };
  auto vertexOf = [&](std::size_t cb, Eigen::Vector3i c, int e) {
    unsigned d = 0;
    for (int axis = 0; axis < 3; ++axis)
      if (c[axis] < 0) c[axis] += kBlockDim, d |= 1u << axis;
    assert(cells[cb].below[d] >= 0);  // a cell with an inside corner is in a cell block
    const auto& cell = cells[static_cast<std::size_t>(cells[cb].below[d])];
    const int o = blockOffset(c.x(), c.y(), c.z());
    const std::uint32_t local = cell.first[o] + ((cell.groups[o] >> (2 * e)) & 3u);
    return Vertex{cell.vertexBase + local, &cell.positions[local]};
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t cb = r.begin(); cb < r.end(); ++cb) {
      if (cancelled()) return;
      auto& cell = cells[cb];
      cell.indices.clear();
      for (int o = 0; o < kBlockVoxels; ++o) {
        const unsigned config = cell.config[o];
        if (config == 0) continue;
        const Eigen::Vector3i c(o >> (2 * kBlockLog2), (o >> kBlockLog2) & (kBlockDim - 1),
                                o & (kBlockDim - 1));
        for (int a = 0; a < 3; ++a) {
          const unsigned lower = config & 1u, upper = (config >> (1 << a)) & 1u;
          if (lower == upper) continue;
          Eigen::Vector3i eu = Eigen::Vector3i::Zero(), ew = Eigen::Vector3i::Zero();
          eu[(a + 1) % 3] = 1;
          ew[(a + 2) % 3] = 1;
          Vertex q[4] = {vertexOf(cb, c, edge(a, 0, 0)), vertexOf(cb, c - eu, edge(a, 1, 0)),
                         vertexOf(cb, c - eu - ew, edge(a, 1, 1)), vertexOf(cb, c - ew, edge(a, 0, 1))};
          if (!lower) std::swap(q[1], q[3]);  // outside below: the outward normal is -a
          const float d02 = (*q[0].position - *q[2].position).squaredNorm();
          const float d13 = (*q[1].position - *q[3].position).squaredNorm();
          if (d02 <= d13)
            cell.indices.insert(cell.indices.end(),
                                {q[0].index, q[1].index, q[2].index, q[0].index, q[2].index, q[3].index});
          else
            cell.indices.insert(cell.indices.end(),
                                {q[1].index, q[2].index, q[3].index, q[1].index, q[3].index, q[0].index});
        }
      }
    }
  });
  if (cancelled()) return false;

  std::uint32_t indices = 0;
  for (auto& cell : cells) {
    cell.indexBase = indices;
    indices += static_cast<std::uint32_t>(cell.indices.size());
  }
  mesh.positions.resize(vertices);
  mesh.normals.resize(vertices);
  mesh.indices.resize(indices);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t cb) {
    const auto& cell = cells[cb];
    std::copy(cell.positions.begin(), cell.positions.end(), mesh.positions.begin() + cell.vertexBase);
    std::copy(cell.normals.begin(), cell.normals.end(), mesh.normals.begin() + cell.vertexBase);
    std::copy(cell.indices.begin(), cell.indices.end(), mesh.indices.begin() + cell.indexBase);
  });
  return true;
}

}  // namespace mpscave::render::detail
