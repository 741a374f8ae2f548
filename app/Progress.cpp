#include "Progress.hpp"

#include <unistd.h>

#include <cmath>

namespace mpscave::app {

Progress::Progress(double total, std::FILE* stream)
    : total_(total), stream_(stream), terminal_(isatty(fileno(stream)) != 0) {
  start_ = lastDraw_ = std::chrono::steady_clock::now();
}

void Progress::update(double simulated, long long steps, const std::string& detail) {
  const auto now = std::chrono::steady_clock::now();
  const double sinceDraw = std::chrono::duration<double>(now - lastDraw_).count();
  if (sinceDraw < (terminal_ ? 0.2 : 10.0)) return;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double stepsPerSecond = static_cast<double>(steps - lastSteps_) / sinceDraw;
  const double fraction = total_ > 0 ? std::min(1.0, simulated / total_) : 1.0;
  const double left = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  char text[256];
  if (terminal_) {
    const int width = 30, filled = static_cast<int>(std::round(fraction * width));
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '-');
    std::snprintf(text, sizeof(text), "\r[%s] t = %.3f / %.3f s  %.0f steps/s  %.0f s left  %s\033[K",
                  bar.c_str(), simulated, total_, stepsPerSecond, left, detail.c_str());
  } else {
    std::snprintf(text, sizeof(text),
                  "progress: t = %.3f / %.3f s (%.0f %%), %.0f steps/s, %.0f s left, %s\n", simulated, total_,
                  100 * fraction, stepsPerSecond, left, detail.c_str());
  }
  std::fputs(text, stream_);
  std::fflush(stream_);
  lastDraw_ = now;
  lastSteps_ = steps;
  drawn_ = true;
}

void Progress::line(const std::string& text) {
  if (terminal_ && drawn_) std::fputs("\r\033[K", stream_);
  std::fputs((text + "\n").c_str(), stream_);
  std::fflush(stream_);
}

void Progress::finish() {
  if (terminal_ && drawn_) std::fputs("\n", stream_);
  std::fflush(stream_);
}

}  // namespace mpscave::app
