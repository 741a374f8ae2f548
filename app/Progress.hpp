#pragma once
// Progress display: a bar redrawn in place on a terminal, plain lines otherwise (logs, CI).

#include <chrono>
#include <cstdio>
#include <string>

namespace mpscave::app {

class Progress {
 public:
  /// `total` in simulated seconds; draws to `stream` (a terminal gets the bar).
  Progress(double total, std::FILE* stream);
  /// Called often; redraws at most a few times per second. `detail` is appended (e.g. dt, iterations).
  void update(double simulated, long long steps, const std::string& detail);
  /// A plain line that stays (outputs, warnings).
  void line(const std::string& text);
  void finish();

 private:
  double total_;
  std::FILE* stream_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_, lastDraw_;
  long long lastSteps_ = 0;
  bool drawn_ = false;
};

}  // namespace mpscave::app
