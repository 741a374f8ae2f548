#pragma once
// Shared helpers for the simulation tests: loading shipped scenes, reading reference data.

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

namespace mpscave::sim::test {

/// A half-plane solid across the scene's domain: solid where normal.(p - point) < 0 (`normal` points into
/// the water, unit), as the scene's one mesh (the shape Simulation::create takes for it; a placeholder mesh
/// is added to the scene).
inline SolidShape halfPlaneSolid(Scene& scene, const Eigen::Vector3d& normal, const Eigen::Vector3d& point) {
  SolidShape shape;
  shape.name = "slope";
  shape.bounds = scene.domain;
  shape.distance = [=](const Eigen::Vector3d& p) { return normal.dot(p - point); };
  SolidMesh mesh;
  mesh.name = shape.name;
  scene.meshes.push_back(mesh);
  return shape;
}

inline std::string assetPath(const std::string& relative) {
  return std::string(MPSCAVE_ASSETS) + "/" + relative;
}

inline Scene shippedScene(const std::string& name) {
  return loadScene(assetPath("scenes/" + name));
}

/// Rows of a CSV with '#' comments and a header line: pairs of the first two columns.
inline std::vector<std::pair<double, double>> readCsvPairs(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("cannot open reference data " + path +
                             " (configure with -DMPSCAVE_SHARED_DATA=/path/to/shared/data)");
  std::vector<std::pair<double, double>> rows;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    double a, b;
    if (s >> a >> b) rows.emplace_back(a, b);
  }
  return rows;
}

}  // namespace mpscave::sim::test
