#pragma once
// The project's own particle rasteriser (no OpenVDB here): signed distances on 8^3 voxel blocks laid out
// like OpenVDB leaf nodes, so the grid is assembled from them without per-voxel tree access.
//
// Particles are sorted into blocks once; each block that a particle can reach gathers the particles of
// its neighbouring blocks and evaluates the field on a dense 512-voxel array, in parallel over blocks.
// Per block the particles come in a fixed order, so the floats are the same on every run and thread count.

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>
#include <utility>
#include <vector>

#include "mpscave/render/Surface.hpp"
#include "mpscave/render/TriangleMesh.hpp"

namespace mpscave::render::detail {

constexpr int kBlockLog2 = 3;
constexpr int kBlockDim = 1 << kBlockLog2;  // = OpenVDB LeafNode<float, 3>::DIM
constexpr int kBlockVoxels = kBlockDim * kBlockDim * kBlockDim;
/// How far from the origin, in voxels along each axis, particles may lie: block keys hold 21 bits an axis
/// (+-2^20 blocks), less a margin for the particles' reach (at most 64 voxels, SurfaceSettings::validate).
constexpr double kMaxVoxelCoordinate = double(1 << 20) * kBlockDim - 1024.0;

/// Voxel (i, j, k) of the grid has its centre at (i, j, k) * voxel size, as in OpenVDB index space.
struct VoxelBlock {
  Eigen::Vector3i origin;               ///< index of voxel (0,0,0) of the block, a multiple of 8
  std::array<float, kBlockVoxels> phi;  ///< m, clamped to +-band; offset (x << 6) | (y << 3) | z
};

inline int blockOffset(int x, int y, int z) {
  return (x << (2 * kBlockLog2)) | (y << kBlockLog2) | z;
}

/// Blocks found by their block coordinate (voxel origin / 8): a sorted table of packed coordinates.
class BlockIndex {
 public:
  explicit BlockIndex(const std::vector<Eigen::Vector3i>& coordinates);
  /// Position in the coordinates given of the block at `c`, -1 if there is none.
  std::int32_t find(const Eigen::Vector3i& c) const;

 private:
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys_;
};

/// The block coordinates of blocks (origin / 8), in their order.
std::vector<Eigen::Vector3i> blockCoordinates(const std::vector<VoxelBlock>& blocks);

struct RasterJob {
  const std::vector<Eigen::Vector3f>* points = nullptr;  ///< m; for planar jobs z is ignored
  bool planar = false;  ///< 2D particles in the x-y plane, extruded to |z| <= slabHalf
  SurfaceMethod method = SurfaceMethod::Smooth;
  float voxel = 0.0f;         ///< m
  float radius = 0.0f;        ///< m
  float searchRadius = 0.0f;  ///< m, smooth only
  float band = 0.0f;          ///< m, half width of the narrow band (half width in voxels * voxel)
  float slabHalf = 0.0f;      ///< m, planar only
};

/// Reusable memory of the rasteriser (kept between reconstructions).
struct RasterScratch {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order;  ///< (block key, particle), sorted
  std::vector<Eigen::Vector3f> sorted;                         ///< positions in voxel units, in block order
  std::vector<std::uint64_t> occupied;                         ///< block keys holding particles
  std::vector<std::uint32_t> occupiedStart;  ///< first entry of each occupied block in sorted
  std::vector<std::uint64_t> candidates;     ///< blocks some particle reaches
  std::vector<float> tiles;                  ///< field values of every candidate tile
  std::vector<char> keep;                    ///< candidate tile not entirely outside
};

/// Fills `out` with every block that holds a voxel inside the band or inside the water (blocks that are
/// entirely outside are left out: the grid's background is +band). Returns false if cancelled.
bool rasteriseBlocks(const RasterJob& job, std::vector<VoxelBlock>& out, RasterScratch& scratch,
                     const std::atomic<bool>* cancel);

/// The narrow band of rasterised blocks, smoothed (no OpenVDB here either):
/// (1) the voxels deeper inside the water than `halfWidth` voxels are set to -band, so that the band
/// follows the surface and not the particles (rasterised fields never go below minus the particle radius
/// inside): deep = every voxel within `halfWidth` face steps is inside (phi < 0), a voxel of a block not
/// in `blocks` counting as outside (openvdb::tools::erodeActiveValues with NN_FACE on the inside mask);
/// (2) `passes` Laplacian smoothing steps of the band's voxels (|phi| < band), each the mean of its six
/// face neighbours: openvdb::tools::LevelSetFilter::laplacian's step (phi + dx^2/6 Laplacian phi),
/// without its renormalisation to a distance (the mesh needs the zero level, and the normals are
/// normalised gradients).
void smoothBand(std::vector<VoxelBlock>& blocks, int halfWidth, float band, int passes);

/// 2D slabs: the faces |z| = slabHalf cut into the smoothed blocks (phi = max(phi, |z| - slabHalf)), so that
/// the filter rounds the profile of the 2D water and not the slab's edges (the rasteriser extruded the
/// water further than the cut). Blocks left entirely outside are dropped.
void cutSlab(std::vector<VoxelBlock>& blocks, float voxel, float band, float slabHalf);

/// Reusable memory of the mesher (kept between reconstructions).
struct MeshScratch {
  /// The cells whose lowest voxel is in one block.
  struct CellBlock {
    std::array<std::int32_t, 8> below;  ///< cell blocks at its coordinate - d, d = bits x y z; -1 none
    std::array<std::uint8_t, kBlockVoxels> config;    ///< inside bits of each cell's corners
    std::array<std::uint32_t, kBlockVoxels> groups;   ///< patch of each crossed edge, 2 bits per edge
    std::array<std::uint32_t, kBlockVoxels> first;    ///< first vertex of each cell, local
    std::vector<Eigen::Vector3f> positions, normals;  ///< its cells' vertices
    std::vector<std::uint32_t> indices;               ///< its edges' triangles
    std::uint32_t vertexBase = 0, indexBase = 0;      ///< in the mesh
  };
  std::vector<CellBlock> cells;
};

/// The zero level of the blocks' field as a triangle mesh (no OpenVDB here), uniform like
/// openvdb::tools::volumeToMesh at adaptivity 0 and with the same points: one vertex per patch of the
/// surface in each voxel cell (the cube between eight voxel centres), at the mean of the patch's crossings
/// of the cell's edges, and one quad per edge crossing joining the vertices of the four cells around the
/// edge, split along its shorter diagonal; counter-clockwise seen from outside (phi >= 0). The patches of a
/// cell are the cycles its crossed edges form through its faces; a face crossed four times is resolved by
/// the bilinear interpolant's saddle (the asymptotic decider), the same way from both cells that share it,
/// so the mesh is closed. Normals are the normalised gradient at each vertex: the trilinear interpolant of
/// the central differences at the cell's eight voxels. A voxel of a block not in `blocks` is outside
/// (+band). Parallel over blocks; the same mesh on every thread count. Returns false if cancelled.
bool meshBlocks(const std::vector<VoxelBlock>& blocks, float voxel, float band, TriangleMesh& mesh,
                MeshScratch& scratch, const std::atomic<bool>* cancel);

}  // namespace mpscave::render::detail
