#pragma once
// Internal to render/surface: the two translation units that include OpenVDB share these declarations.
// Nothing outside render/surface includes this header.

#include <openvdb/openvdb.h>
#include <openvdb/util/NullInterrupter.h>

#include <atomic>
#include <mutex>
#include <vector>

#include "BlockRasteriser.hpp"
#include "mpscave/render/Surface.hpp"

namespace mpscave::render {

/// A grid given, or one assembled from blocks when first asked for (the live pipeline never asks: only
/// exports and measurements read the level set).
struct LevelSet::Impl {
  explicit Impl(openvdb::FloatGrid::Ptr grid) : grid_(std::move(grid)) {}
  Impl(std::vector<detail::VoxelBlock> blocks, double voxel, float band)
      : blocks_(std::move(blocks)), voxel_(voxel), band_(band) {}
  openvdb::FloatGrid::ConstPtr grid() const;  // SurfaceReconstructor.cpp
  double voxelSize() const { return grid_ ? grid_->voxelSize()[0] : voxel_; }

 private:
  mutable std::once_flag once_;
  mutable openvdb::FloatGrid::Ptr grid_;
  mutable std::vector<detail::VoxelBlock> blocks_;  // given back once the grid is made
  double voxel_ = 0.0;
  float band_ = 0.0f;
};

namespace detail {

/// OpenVDB's interrupter interface over the reconstructor's cancel flag.
struct CancelInterrupter : openvdb::util::NullInterrupter {
  explicit CancelInterrupter(const std::atomic<bool>* flag) : flag_(flag) {}
  bool wasInterrupted(int /*percent*/ = -1) override {
    return flag_ && flag_->load(std::memory_order_relaxed);
  }

 private:
  const std::atomic<bool>* flag_;
};

/// The reference path: openvdb::tools::ParticlesToLevelSet (spheres) or
/// openvdb::points::rasterizeSmoothSpheres (smooth) on 3D points. Returns nullptr when interrupted.
openvdb::FloatGrid::Ptr rasteriseWithOpenVdb(const RasterJob& job, int halfWidth,
                                             CancelInterrupter& interrupter);

}  // namespace detail
}  // namespace mpscave::render
