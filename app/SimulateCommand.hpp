#pragma once
// `mpscave simulate SCENE --out DIR [--until T] [--threads N]`.

#include <string>

namespace mpscave::app {

struct SimulateOptions {
  std::string scene;
  std::string out;
  double until = -1.0;  ///< s; negative: the scene's end time (may lie beyond it)
  int threads = 0;      ///< 0: all cores
  bool quiet = false;
  bool surface = false;  ///< also write surface_NNNNN.ply per output
};

/// Loads the scene (InputError on bad input, before anything is written), runs it, writes the VTU series,
/// diagnostics.csv and summary.json. Returns the exit code: 0 done, 4 simulation failure.
int runSimulateCommand(const SimulateOptions& options);

}  // namespace mpscave::app
