#pragma once
// Error types of the vr layer. Libraries throw; only app/main.cpp turns them into exit codes.

#include <stdexcept>
#include <string>

namespace mpscave::vr {

/// Bad user input (a display configuration, a tracking configuration, path or log): names the file, the
/// place in it (a JSON pointer, "line N", or a wall) and what was expected. Exit code 2.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& place, const std::string& what)
      : std::runtime_error(file + (place.empty() ? std::string() : ": " + place) + ": " + what) {}
};

}  // namespace mpscave::vr
