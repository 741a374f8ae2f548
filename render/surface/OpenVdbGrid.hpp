#pragma once
// Internal to render/surface: the two translation units that include OpenVDB share these declarations.
// Nothing outside render/surface includes this header.

#include <openvdb/openvdb.h>
#include <openvdb/util/NullInterrupter.h>

#include <atomic>
#include <vector>

#include "BlockRasteriser.hpp"
#include "mpscave/render/Surface.hpp"

namespace mpscave::render {

struct LevelSet::Impl {
  openvdb::FloatGrid::Ptr grid;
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
