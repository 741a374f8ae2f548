#pragma once
// Shared helpers of the vr tests.

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <string>

#include "mpscave/vr/Display.hpp"

namespace mpscave::vr::test {

inline std::string asset(const std::string& name) { return std::string(MPSCAVE_ASSETS) + "/displays/" + name; }

/// A scratch folder for one test, emptied first.
inline std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("mpscave_vr_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string writeFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

/// Normalised device coordinates of a world point seen by a view.
inline Eigen::Vector3f ndc(const render::View& v, const Eigen::Vector3f& p) {
  const Eigen::Vector4f c = v.projection * v.view * Eigen::Vector4f(p.x(), p.y(), p.z(), 1.0f);
  return c.head<3>() / c.w();
}

}  // namespace mpscave::vr::test
