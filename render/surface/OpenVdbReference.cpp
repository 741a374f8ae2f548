// The reference rasterisers: OpenVDB's own particle-to-level-set tools, as the issue names them. The
// reconstructor's default is its block rasteriser (BlockRasteriser.cpp); tests compare the two fields and
// the benchmark times them side by side.

#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointRasterizeSDF.h>
#include <openvdb/tools/ParticlesToLevelSet.h>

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
