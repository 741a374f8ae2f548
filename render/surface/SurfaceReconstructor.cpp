// Surface reconstruction: rasterise, keep the band near the surface and smooth it, mesh. The project's path
// stays on blocks (BlockRasteriser.cpp, BlockMesher.cpp) and assembles an OpenVDB grid only when the level
// set is read; the reference path is OpenVDB's (its rasterisers, erosion, openvdb::tools::LevelSetFilter,
// openvdb::tools::volumeToMesh, normals from the grid's gradient). One of the two translation units that
// include OpenVDB.

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <mutex>
#include <sstream>

#include "OpenVdbGrid.hpp"

namespace mpscave::render {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// OpenVDB's trees allocate their upper nodes whole (a level-2 node of a float tree: 32^3 entries, 264 KB),
/// and every surface builds and frees a dozen temporary trees (band mask, erosion, filter, mesher). With
/// glibc's defaults the freed pages go back to the kernel at every surface and are faulted in again at the
/// next (a room-sized surface: a quarter of its time in page faults). Freed memory is kept for reuse
/// instead (the process holds the peak of its surfaces' memory, a few MB per surface's tens of thousands
/// of voxels).
void keepFreedMemory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // blocks below 32 MB from the heap, not from mmap
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // and the heap's top not given back below 256 MB free
#endif
}

void initialiseOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] {
    openvdb::initialize();
    keepFreedMemory();
  });
}

openvdb::FloatGrid::Ptr emptyGrid(double voxel, float band) {
  auto grid = openvdb::FloatGrid::create(band);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("surface");
  return grid;
}

/// Assembles the grid from blocks: leaves built in parallel, linked into the tree in one pass, the blocks
/// entirely inside or outside pruned to tiles.
openvdb::FloatGrid::Ptr gridFromBlocks(const std::vector<detail::VoxelBlock>& blocks, double voxel,
                                       float band) {
  using Leaf = openvdb::FloatTree::LeafNodeType;
  auto grid = emptyGrid(voxel, band);
  std::vector<Leaf*> leaves(blocks.size(), nullptr);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, blocks.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t b = r.begin(); b < r.end(); ++b) {
          const auto& block = blocks[b];
          auto* leaf =
              new Leaf(openvdb::Coord(block.origin.x(), block.origin.y(), block.origin.z()), band, false);
          for (openvdb::Index i = 0; i < Leaf::SIZE; ++i) {
            const float v = block.phi[i];
            leaf->setValueOnly(i, v);
            if (std::abs(v) < band) leaf->setValueOn(i);
          }
          leaves[b] = leaf;
        }
      });
  auto& tree = grid->tree();
  for (Leaf* leaf : leaves) tree.addLeaf(leaf);
  openvdb::tools::pruneLevelSet(tree);
  return grid;
}

/// Switches off the voxels deeper inside the water than the band, so that the band follows the surface
/// and not the particles. Rasterised fields never go below minus the particle radius inside, which would
/// keep the whole interior active: the inside mask is eroded by the band's width and what remains is set
/// to the inside background.
void keepBandOnly(openvdb::FloatGrid& grid, int halfWidth) {
  using BoolLeaf = openvdb::BoolTree::LeafNodeType;
  const float band = grid.background();
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
  std::vector<BoolLeaf*> inside(leaves.leafCount(), nullptr);
  leaves.foreach ([&](const openvdb::FloatTree::LeafNodeType& leaf, std::size_t n) {
    auto* mask = new BoolLeaf(leaf.origin(), false);
    for (auto it = leaf.cbeginValueAll(); it; ++it)
      if (*it < 0.0f) mask->setValueOn(it.pos(), true);
    inside[n] = mask;
  });
  openvdb::BoolTree mask(false);
  for (BoolLeaf* m : inside) mask.addLeaf(m);
  openvdb::tools::erodeActiveValues(mask, halfWidth, openvdb::tools::NN_FACE, openvdb::tools::IGNORE_TILES);
  leaves.foreach ([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
    const BoolLeaf* m = mask.probeConstLeaf(leaf.origin());
    if (!m) return;
    for (auto it = m->cbeginValueOn(); it; ++it) leaf.setValueOff(it.pos(), -band);
  });
  openvdb::tools::pruneLevelSet(grid.tree());
}

/// The level set's gradient (up to the voxel size) at index-space point u: the trilinear interpolant of the
/// central differences at the 8 voxels around u, which is the difference of two trilinear samples one voxel
/// either side of u along each axis, from the 32 voxels that involves instead of 6 x 8 lookups.
Eigen::Vector3d gradientAt(const openvdb::FloatGrid::ConstAccessor& accessor, const openvdb::Vec3d& u) {
  const openvdb::Coord c0 = openvdb::Coord::floor(u);
  const openvdb::Vec3d f = u - c0.asVec3d();
  // v[i + 1][j + 1][k + 1] = phi(c0 + (i, j, k)) for i, j, k in -1..2 with at most one of them outside 0..1
  double v[4][4][4];
  for (int i = -1; i <= 2; ++i)
    for (int j = -1; j <= 2; ++j)
      for (int k = -1; k <= 2; ++k)
        if ((i < 0 || i > 1) + (j < 0 || j > 1) + (k < 0 || k > 1) <= 1)
          v[i + 1][j + 1][k + 1] = accessor.getValue(c0.offsetBy(i, j, k));
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) {
        const double w = (i ? f.x() : 1 - f.x()) * (j ? f.y() : 1 - f.y()) * (k ? f.z() : 1 - f.z());
        const int a = i + 1, b = j + 1, c = k + 1;
        g += w * Eigen::Vector3d(v[a + 1][b][c] - v[a - 1][b][c], v[a][b + 1][c] - v[a][b - 1][c],
                                 v[a][b][c + 1] - v[a][b][c - 1]);
      }
  return g;
}

/// volumeToMesh's mesh: outward counter-clockwise triangles (volumeToMesh winds clockwise seen from outside)
/// and normals from the level set's gradient at each vertex.
TriangleMesh toTriangleMesh(const openvdb::FloatGrid& grid, double adaptivity) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, triangles, quads, 0.0, adaptivity);

  TriangleMesh mesh;
  mesh.positions.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    mesh.positions[i] = {points[i].x(), points[i].y(), points[i].z()};
  mesh.indices.reserve(3 * triangles.size() + 6 * quads.size());
  for (const auto& t : triangles) mesh.indices.insert(mesh.indices.end(), {t[0], t[2], t[1]});
  for (const auto& q : quads) mesh.indices.insert(mesh.indices.end(), {q[0], q[3], q[2], q[0], q[2], q[1]});

  mesh.normals.resize(points.size());
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, points.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
        const openvdb::FloatGrid::ConstAccessor accessor = grid.getConstAccessor();
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
          const Eigen::Vector3d g =
              gradientAt(accessor, grid.transform().worldToIndex(openvdb::Vec3d(points[i])));
          const double len = g.norm();
          mesh.normals[i] = len > 0 ? Eigen::Vector3f((g / len).cast<float>()) : Eigen::Vector3f(0, 0, 1);
        }
      });
  return mesh;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// Settings

const char* toString(SurfaceMethod m) {
  return m == SurfaceMethod::Spheres ? "spheres" : "smooth";
}
const char* toString(Rasteriser r) {
  return r == Rasteriser::Blocks ? "blocks" : "openvdb";
}
const char* toString(Mesher m) {
  return m == Mesher::Blocks ? "blocks" : "openvdb";
}

SurfaceSettings SurfaceSettings::forMethod(SurfaceMethod method) {
  SurfaceSettings s;
  s.method = method;
  if (method == SurfaceMethod::Spheres) {
    s.voxelSize = 0.5;       // at 1 l0 the union's bumps alias into the mesh
    s.particleRadius = 0.9;  // reaches the lattice's cube centres (0.87 l0): no voids inside the water
  }
  return s;
}

void SurfaceSettings::validate(double l0) const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("surface settings: " + what); };
  if (!(l0 > 0.0) && lengthUnit == LengthUnit::L0) fail("lengths are given in l0 but the snapshot has no l0");
  const double h = metres(voxelSize, l0), r = metres(particleRadius, l0), R = metres(searchRadius, l0);
  if (!(h > 0.0) || !std::isfinite(h)) fail("voxel size must be > 0");
  if (!(r > 0.0) || !std::isfinite(r)) fail("particle radius must be > 0");
  if (method == SurfaceMethod::Smooth && !(R >= r)) fail("search radius must be >= the particle radius");
  if (halfWidth < 2 || halfWidth > 10) fail("half width must be 2 to 10 voxels");
  if (smoothingPasses < 0 || smoothingPasses > 50) fail("smoothing passes must be 0 to 50");
  if (!(adaptivity >= 0.0 && adaptivity <= 1.0)) fail("adaptivity must be in [0, 1]");
  if (!(slabThickness > 0.0)) fail("slab thickness must be > 0");
  const double reach = method == SurfaceMethod::Smooth ? R : r + halfWidth * h;
  if (reach / h > 64.0) fail("particles reach more than 64 voxels: the voxel is too small for the radius");
}

// ---------------------------------------------------------------------------------------------------------
// LevelSet

openvdb::FloatGrid::ConstPtr LevelSet::Impl::grid() const {
  std::call_once(once_, [this] {
    if (grid_) return;
    grid_ = gridFromBlocks(blocks_, voxel_, band_);
    std::vector<detail::VoxelBlock>().swap(blocks_);
  });
  return grid_;
}

LevelSet::LevelSet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LevelSet::~LevelSet() = default;

double LevelSet::voxelSize() const {
  return impl_->voxelSize();
}
std::size_t LevelSet::activeVoxelCount() const {
  return impl_->grid()->activeVoxelCount();
}

double LevelSet::valueAt(const Eigen::Vector3d& point) const {
  const openvdb::FloatGrid& grid = *impl_->grid();
  const openvdb::FloatGrid::ConstAccessor accessor = grid.getConstAccessor();  // outlives the sampler
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sample(
      accessor, grid.transform());
  return sample.wsSample(openvdb::Vec3d(point.x(), point.y(), point.z()));
}

void LevelSet::writeVdb(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  try {
    openvdb::io::File file(tmp);
    file.write(openvdb::GridCPtrVec{impl_->grid()});
    file.close();
  } catch (const openvdb::Exception& e) {
    throw std::runtime_error("cannot write " + path + ": " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

std::shared_ptr<const LevelSet> LevelSet::readVdb(const std::string& path) {
  initialiseOpenVdb();
  try {
    openvdb::io::File file(path);
    file.open();
    openvdb::GridPtrVecPtr grids = file.getGrids();
    file.close();
    for (const auto& base : *grids)
      if (auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base))
        return std::make_shared<const LevelSet>(std::make_unique<Impl>(grid));
  } catch (const openvdb::Exception& e) {
    throw std::runtime_error(path + ": cannot read as OpenVDB: " + e.what());
  }
  throw std::runtime_error(path + ": holds no float grid");
}

// ---------------------------------------------------------------------------------------------------------
// SurfaceReconstructor

struct SurfaceReconstructor::Buffers {
  std::vector<Eigen::Vector3f> points;
  std::vector<detail::VoxelBlock> blocks;
  detail::RasterScratch scratch;
  detail::MeshScratch meshScratch;
};

SurfaceReconstructor::SurfaceReconstructor(SurfaceSettings settings)
    : settings_(settings), buffers_(std::make_unique<Buffers>()) {
  initialiseOpenVdb();
}
SurfaceReconstructor::~SurfaceReconstructor() = default;
SurfaceReconstructor::SurfaceReconstructor(SurfaceReconstructor&&) noexcept = default;
SurfaceReconstructor& SurfaceReconstructor::operator=(SurfaceReconstructor&&) noexcept = default;

std::optional<Surface> SurfaceReconstructor::reconstruct(const sim::Snapshot& snap,
                                                         const std::atomic<bool>* cancel) {
  const SurfaceSettings& st = settings_;
  st.validate(snap.l0);
  const bool planar = snap.dimension == 2;
  if (planar && st.rasteriser == Rasteriser::OpenVdb)
    throw std::invalid_argument(
        "surface settings: the openvdb rasteriser reads 3D snapshots only; 2D slabs use blocks");
  auto cancelled = [cancel] { return cancel && cancel->load(std::memory_order_relaxed); };

  // Fluid particles only; a position that is not finite, or beyond the rasteriser's reach (block keys,
  // voxel coordinates in int), is bad input, named.
  const double voxel = st.metres(st.voxelSize, snap.l0);
  const double reach = detail::kMaxVoxelCoordinate * voxel;
  auto& pts = buffers_->points;
  pts.clear();
  for (std::size_t i = 0; i < snap.size(); ++i) {
    if (snap.types[i] != sim::ParticleType::Fluid) continue;
    const Eigen::Vector3f& p = snap.positions[i];
    if (!p.allFinite()) {
      std::ostringstream msg;
      msg << "particle " << i << " has a non-finite position (" << p.x() << ", " << p.y() << ", " << p.z()
          << "): the snapshot cannot be meshed";
      throw SurfaceInputError(msg.str());
    }
    const Eigen::Vector3f q = planar ? Eigen::Vector3f(p.x(), p.y(), 0.0f) : p;
    if (!(q.cast<double>().cwiseAbs().maxCoeff() < reach)) {
      std::ostringstream msg;
      msg << "a particle lies at (" << q.transpose() << "), beyond " << reach
          << " m from the origin, the furthest that voxels of " << voxel
          << " m reach: the snapshot cannot be meshed at this voxel size";
      throw SurfaceInputError(msg.str());
    }
    pts.push_back(q);
  }

  detail::RasterJob job;
  job.points = &pts;
  job.planar = planar;
  job.method = st.method;
  job.voxel = static_cast<float>(voxel);
  job.radius = static_cast<float>(st.metres(st.particleRadius, snap.l0));
  job.searchRadius = static_cast<float>(st.metres(st.searchRadius, snap.l0));
  job.band = static_cast<float>(st.halfWidth * static_cast<double>(job.voxel));
  const float slabHalf = static_cast<float>(0.5 * st.slabThickness);
  const bool filtered = st.smoothingPasses > 0;
  job.slabHalf = filtered ? slabHalf + 2.0f * job.band : slabHalf;  // cut back after the filter

  Surface out;
  out.particles = pts.size();
  out.time = snap.time;
  out.step = snap.step;

  auto t0 = Clock::now();
  auto lap = [&t0] {
    const double ms = msSince(t0);
    t0 = Clock::now();
    return ms;
  };
  auto& blocks = buffers_->blocks;
  if (st.rasteriser == Rasteriser::Blocks) {
    if (!detail::rasteriseBlocks(job, blocks, buffers_->scratch, cancel)) return std::nullopt;
    out.times.rasterise = lap();
    // The band and its smoothing on the blocks: the same surface as keepBandOnly and LevelSetFilter on
    // the grid give (its quality figures within 0.1 % volume and 0.001 l0), 5x faster (flood_room
    // knee-deep: 0.5 ms instead of 2.9 on two threads).
    detail::smoothBand(blocks, st.halfWidth, job.band, st.smoothingPasses);
    if (planar && filtered) detail::cutSlab(blocks, job.voxel, job.band, slabHalf);
    if (cancelled()) return std::nullopt;
    if (st.mesher == Mesher::Blocks && st.adaptivity == 0.0) {
      out.times.filter = lap();
      if (!detail::meshBlocks(blocks, job.voxel, job.band, out.mesh, buffers_->meshScratch, cancel))
        return std::nullopt;
      out.times.mesh = lap();
      // The grid only if someone reads it; the next snapshot rasterises into fresh blocks.
      const std::size_t kept = blocks.size();
      out.levelSet = std::make_shared<const LevelSet>(
          std::make_unique<LevelSet::Impl>(std::move(blocks), job.voxel, job.band));
      blocks = {};
      blocks.reserve(kept);
      return out;
    }
  }
  openvdb::FloatGrid::Ptr grid;
  detail::CancelInterrupter interrupter(cancel);
  if (st.rasteriser == Rasteriser::Blocks) {
    grid = gridFromBlocks(blocks, job.voxel, job.band);
  } else if (pts.empty()) {
    grid = emptyGrid(job.voxel, job.band);
    out.times.rasterise = lap();
  } else {
    grid = detail::rasteriseWithOpenVdb(job, st.halfWidth, interrupter);
    if (!grid) return std::nullopt;
    grid->setName("surface");
    keepBandOnly(*grid, st.halfWidth);
    out.times.rasterise = lap();
    if (cancelled()) return std::nullopt;
    // OpenVDB's own smoothing for OpenVDB's own rasteriser (the reference path).
    openvdb::tools::LevelSetFilter<openvdb::FloatGrid, openvdb::FloatGrid, detail::CancelInterrupter> filter(
        *grid, &interrupter);
    filter.setSpatialScheme(openvdb::math::FIRST_BIAS);  // the WENO5 default is 3-4x slower (debian-notes)
    filter.setTemporalScheme(openvdb::math::TVD_RK1);
    filter.setNormCount(1);
    for (int pass = 0; pass < st.smoothingPasses; ++pass) {
      filter.laplacian();
      if (cancelled()) return std::nullopt;
    }
  }
  if (cancelled()) return std::nullopt;
  out.times.filter = lap();
  out.mesh = toTriangleMesh(*grid, st.adaptivity);
  out.times.mesh = lap();
  if (cancelled()) return std::nullopt;
  out.levelSet = std::make_shared<const LevelSet>(std::make_unique<LevelSet::Impl>(grid));
  return out;
}

}  // namespace mpscave::render
