#include "SceneGeometry.hpp"

#include <Eigen/Geometry>
#include <stdexcept>

#include "mpscave/render/MeshImport.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Errors.hpp"

namespace mpscave::app {

std::vector<render::SceneMesh> sceneStatics(const sim::Scene& scene) {
  std::vector<render::SceneMesh> statics;  // the scene's meshes first, in order
  for (std::size_t k = 0; k < scene.meshes.size(); ++k) {
    const sim::SolidMesh& m = scene.meshes[k];
    const std::string where = "/meshes/" + std::to_string(k);
    render::ImportOptions io;
    io.scale = m.scale;
    io.fileUp = m.fileUpY ? render::UpAxis::Y : render::UpAxis::Z;
    io.sceneUp = render::UpAxis::Z;
    io.translation = m.translation.cast<float>();
    io.colour = m.colour.cast<float>();
    render::SceneMesh mesh;
    try {
      mesh = render::importMesh(m.file, io);
    } catch (const std::runtime_error& e) {
      throw sim::InputError(scene.file, where + "/file", e.what());
    }
    mesh.name = m.name;
    mesh.colour = m.colour.cast<float>();  // the scene's colour wins over the file's
    if (mesh.mesh.empty()) throw sim::InputError(scene.file, where + "/file", m.file + " has no triangles");
    if (!(render::enclosedVolume(mesh.mesh) > 0.0))
      throw sim::InputError(scene.file, where + "/file",
                            m.file + " encloses no volume (open, or its faces wind inward): solids must be closed");
    statics.push_back(std::move(mesh));
  }
  if (scene.dimension == 3) {
    // The tank's floor (its walls would hide the water from a viewer beside it: they count as glass).
    if (scene.tank) {
      const sim::Tank& t = *scene.tank;
      const float thickness = static_cast<float>((t.wallLayers + t.dummyLayers) * scene.l0);
      const Eigen::Vector3f lo = t.inner.min.cast<float>(), hi = t.inner.max.cast<float>();
      statics.push_back({"tank floor",
                         render::boxMesh({lo.x() - thickness, lo.y() - thickness, lo.z() - thickness},
                                         {hi.x() + thickness, hi.y() + thickness, lo.z()}),
                         {0.55f, 0.55f, 0.58f}});
    }
    for (std::size_t k = 0; k < scene.obstacles.size(); ++k)
      statics.push_back({"obstacle " + std::to_string(k),
                         render::boxMesh(scene.obstacles[k].min.cast<float>(), scene.obstacles[k].max.cast<float>()),
                         {0.6f, 0.45f, 0.3f}});
  }
  return statics;
}

SceneGeometry loadSceneGeometry(const sim::Scene& scene) {
  SceneGeometry g;
  g.statics = sceneStatics(scene);
  const double l0 = scene.l0;
  for (std::size_t k = 0; k < scene.meshes.size(); ++k) {
    const sim::SolidMesh& m = scene.meshes[k];
    const render::TriangleMesh& mesh = g.statics[k].mesh;
    // Exact distances where the particles are placed: l0/2 outside, the wall and dummy layers inside.
    const double outside = 1.5 * l0, inside = (m.wallLayers + m.dummyLayers + 1.5) * l0;
    std::shared_ptr<const render::LevelSet> level = render::meshLevelSet(mesh, 0.5 * l0, outside, inside);
    sim::SolidShape shape;
    shape.name = m.name;
    shape.wallLayers = m.wallLayers;
    shape.dummyLayers = m.dummyLayers;
    Eigen::AlignedBox3f box;
    for (const auto& p : mesh.positions) box.extend(p);
    shape.bounds.min = box.min().cast<double>() - Eigen::Vector3d::Constant(l0);
    shape.bounds.max = box.max().cast<double>() + Eigen::Vector3d::Constant(l0);
    shape.distance = [level](const Eigen::Vector3d& p) { return level->valueAt(p); };
    g.solids.push_back(std::move(shape));
  }
  return g;
}

std::unique_ptr<sim::Simulation> createSimulation(const sim::Scene& scene, const SceneGeometry& geometry) {
  return sim::Simulation::create(scene, geometry.solids);
}

std::unique_ptr<sim::Simulation> createSimulation(const sim::Scene& scene) {
  return createSimulation(scene, loadSceneGeometry(scene));
}

}  // namespace mpscave::app
