#pragma once
// `mpscave bake SCENE --out CACHE`: runs a scene and stores its frames (and, with --meshes, the water
// surface of each) in a particle cache. `mpscave play CACHE --display ...`: shows the cache through a
// display, off-screen frame by frame or in a window at real-time rate; a truncated or damaged cache is
// reported and the frames before the damage play.

#include <string>

#include "RenderCommand.hpp"

namespace mpscave::app {

struct BakeOptions {
  std::string scene;
  std::string out;
  double until = -1.0;  ///< s; negative: the scene's end
  bool meshes = false;
  int threads = 0;
  bool quiet = false;
};
int runBakeCommand(const BakeOptions& options);

struct PlayOptions {
  std::string cache;
  double speed = 1.0;  ///< simulated seconds per wall second in a window
  RenderOptions render;  ///< display, tracking, window, out, frames, pixel scale, stereo, ...
};
int runPlayCommand(const PlayOptions& options);

}  // namespace mpscave::app
