#pragma once
// `mpscave run SCENE --display DISPLAY`: the live pipeline (../shared/docs/design.md, Threads). A simulation
// thread steps and publishes snapshots, a surface thread turns the newest into a mesh, the render thread
// (this one) draws the newest mesh through the display with the head pose sampled just before each frame.
// Live (in windows): the simulation is paced to real time when it is faster, and the newest state is shown
// when it is slower (skipped snapshots are counted). Off-screen (--offscreen --frames N --out DIR): the
// same threads in lock step, frame k showing the state at k / fps, so the images are the same every run.

#include <string>

#include "RenderCommand.hpp"

namespace mpscave::app {

struct RunOptions {
  std::string scene;
  bool offscreen = false;
  int threads = 0;
  RenderOptions render;  ///< display, tracking, frames, fps, out, window options
};

/// Exit codes as main's; 4 when the simulation fails (the frames before stay written).
int runRunCommand(const RunOptions& options);

}  // namespace mpscave::app
