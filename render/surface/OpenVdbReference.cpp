// The reference rasterisers: OpenVDB's own particle-to-level-set tools, as the issue names them. The
// reconstructor's default is its block rasteriser (BlockRasteriser.cpp); tests compare the two fields and
// the benchmark times them side by side. Also the level set of a closed scene mesh (meshLevelSet), which
// turns furniture and buildings into wall particles.

#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointRasterizeSDF.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/ParticlesToLevelSet.h>

#include <stdexcept>

#include "OpenVdbGrid.hpp"

namespace mpscave::render::detail {
namespace {

/// The particle list interface ParticlesToLevelSet expects.
struct ParticleList {
  using PosType = openvdb::Vec3R;
  const std::vector<Eigen::Vector3f>* points;
  double radius;
  std::size_t size() const { return points->size(); }
  void getPos(std::size_t i, openvdb::Vec3R& p) const {
    const Eigen::Vector3f& q = (*points)[i];
    p = openvdb::Vec3R(q.x(), q.y(), q.z());
  }
  void getPosRad(std::size_t i, openvdb::Vec3R& p, openvdb::Real& r) const {
    getPos(i, p);
    r = radius;
  }
};

}  // namespace

openvdb::FloatGrid::Ptr rasteriseWithOpenVdb(const RasterJob& job, int halfWidth,
                                             CancelInterrupter& interrupter) {
  const double h = job.voxel;
  if (job.method == SurfaceMethod::Spheres) {
    auto grid = openvdb::createLevelSet<openvdb::FloatGrid>(h, halfWidth);
    openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid, void, CancelInterrupter> raster(*grid,
                                                                                            &interrupter);
    raster.setRmin(1e-3);  // the default (1.5 voxels) silently drops particles smaller than that
    raster.rasterizeSpheres(ParticleList{job.points, job.radius}, job.radius);
    raster.finalize(true);
    return interrupter.wasInterrupted() ? nullptr : grid;
  }
  std::vector<openvdb::Vec3f> positions(job.points->size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Eigen::Vector3f& q = (*job.points)[i];
    positions[i] = openvdb::Vec3f(q.x(), q.y(), q.z());
  }
  auto transform = openvdb::math::Transform::createLinearTransform(h);
  const openvdb::points::PointAttributeVector<openvdb::Vec3f> wrapper(positions);
  auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(wrapper, *transform);
  auto points =
      openvdb::points::createPointDataGrid<openvdb::points::NullCodec, openvdb::points::PointDataGrid>(
          *index, wrapper, *transform);
  auto grid = openvdb::points::rasterizeSmoothSpheres<openvdb::points::PointDataGrid, openvdb::FloatGrid,
                                                      openvdb::points::NullFilter, CancelInterrupter>(
      *points, job.radius, job.searchRadius, halfWidth, transform, openvdb::points::NullFilter(),
      &interrupter);
  return interrupter.wasInterrupted() ? nullptr : grid;
}

}  // namespace mpscave::render::detail

namespace mpscave::render {

std::shared_ptr<const LevelSet> meshLevelSet(const TriangleMesh& mesh, double voxelSize, double exteriorWidth,
                                             double interiorWidth) {
  if (!(voxelSize > 0) || !(exteriorWidth > 0) || !(interiorWidth > 0))
    throw std::invalid_argument("meshLevelSet: voxel size and band widths must be positive");
  if (mesh.empty()) throw std::invalid_argument("meshLevelSet: the mesh has no triangles");
  std::vector<openvdb::Vec3s> points(mesh.positions.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    points[i] = openvdb::Vec3s(mesh.positions[i].x(), mesh.positions[i].y(), mesh.positions[i].z());
  std::vector<openvdb::Vec3I> triangles(mesh.triangleCount());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    triangles[t] = openvdb::Vec3I(mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]);
  const std::vector<openvdb::Vec4I> quads;
  auto transform = openvdb::math::Transform::createLinearTransform(voxelSize);
  auto grid = openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
      *transform, points, triangles, quads, static_cast<float>(exteriorWidth / voxelSize),
      static_cast<float>(interiorWidth / voxelSize));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("solid");
  return std::make_shared<const LevelSet>(std::make_unique<LevelSet::Impl>(grid));
}

}  // namespace mpscave::render
