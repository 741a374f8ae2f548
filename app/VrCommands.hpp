#pragma once
// `mpscave display FILE`: checks a display file and prints its screens and their frusta for a head pose.
// `mpscave tracking SPEC`: watches a tracking source live (DTrack, a path, a replay), optionally recording
// it to a log that `--tracking replay:LOG` plays back.

#include <string>
#include <vector>

namespace mpscave::app {

struct DisplayOptions {
  std::string file;
  std::vector<double> head;  ///< x,y,z in tracker space; default: the default head (0, 1.6, 0)
};
int runDisplayCommand(const DisplayOptions& options);

struct TrackingOptions {
  std::string spec;
  double seconds = 10.0;
  double rate = 60.0;   ///< polls per second
  std::string record;   ///< log file
  bool quiet = false;
};
int runTrackingCommand(const TrackingOptions& options);

}  // namespace mpscave::app
