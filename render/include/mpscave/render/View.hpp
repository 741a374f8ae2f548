#pragma once
// What the renderer is asked to draw: views (matrices, a viewport, a target), nothing about walls, eyes or
// tracking.

#include <Eigen/Core>
#include <vector>

namespace mpscave::render {

struct Viewport {
  int x = 0, y = 0;  ///< pixels from the target's top-left corner
  int width = 0, height = 0;
};

struct View {
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();        ///< world to eye
  Eigen::Matrix4f projection = Eigen::Matrix4f::Identity();  ///< eye to clip
  Viewport viewport;
  int target = 0;  ///< index into the frame's targets
};

/// An image the views draw into (an off-screen buffer here; a window or swapchain image later).
struct TargetSize {
  int width = 0, height = 0;
};

}  // namespace mpscave::render
