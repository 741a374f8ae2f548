#include "SceneGeometry.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "mpscave/render/MeshImport.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Errors.hpp"

namespace mpscave::app {
namespace {

/// Where a closed mesh is thinner than `required` (m), probed from its triangles: from each one's centroid
/// and the points halfway to its corners, a ray into the solid along the face's inward normal, marched by
/// the level set's distance (at least l0/16 a step; it cannot jump a surface by more), ends where the
/// distance passes +tolerance: the level set's trilinear corners round a box's edges by less, so only a
/// real far face ends a ray. Returns the thinnest such place, if any is thinner.
struct ThinPart {
  Eigen::Vector3d at;
  double thickness;
};
std::optional<ThinPart> thinnestPart(const render::TriangleMesh& mesh, const render::LevelSet& level,
                                     double required, double l0) {
  const double tolerance = 0.15 * l0, minStep = l0 / 16.0;
  std::optional<ThinPart> thinnest;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3d a = mesh.positions[mesh.indices[3 * t]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[mesh.indices[3 * t + 1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[mesh.indices[3 * t + 2]].cast<double>();
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    if (!(cross.norm() > 0.0)) continue;
    const Eigen::Vector3d inward = -cross.normalized(), centroid = (a + b + c) / 3.0;
    for (const Eigen::Vector3d& start :
         {centroid, Eigen::Vector3d(0.5 * (centroid + a)), Eigen::Vector3d(0.5 * (centroid + b)),
          Eigen::Vector3d(0.5 * (centroid + c))}) {
      for (double depth = minStep; depth < required + tolerance;) {
        const double phi = level.valueAt(start + depth * inward);
        if (phi > tolerance) {
          const double thickness = depth - tolerance;
          if (thickness < required && (!thinnest || thickness < thinnest->thickness))
            thinnest = ThinPart{start, thickness};
          break;
        }
        depth += std::max(std::abs(phi), minStep);
      }
    }
  }
  return thinnest;
}

}  // namespace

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
    Eigen::Vector3f hole = Eigen::Vector3f::Zero();
    if (const render::TopologyDefects d = render::solidTopologyDefects(mesh.mesh, &hole); d.openEdges > 0) {
      std::ostringstream message;
      message << m.file << " is not closed: " << d.openEdges
              << " of its edges are not shared by two triangles of opposite winding (one at " << hole.x()
              << ", " << hole.y() << ", " << hole.z()
              << " m in the scene): a solid's surface must have no hole, or its inside is undefined";
      throw sim::InputError(scene.file, where + "/file", message.str());
    }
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

render::SceneMesh bodyMesh(const sim::Body& body) {
  render::SceneMesh m;
  m.name = body.name;
  m.colour = {0.8f, 0.45f, 0.25f};
  if (body.shape == sim::BodyShape::Box) {
    const Eigen::Vector3f half = (0.5 * body.size).cast<float>();
    m.mesh = render::boxMesh(-half, half);
  } else {
    m.mesh =
        render::capsuleMesh(static_cast<float>(body.radius),
                            body.shape == sim::BodyShape::Capsule ? static_cast<float>(body.length) : 0.0f);
  }
  return m;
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
    // Distance walls, as for boxes (sim::loadScene): water on two sides of a part thinner than the walls'
    // reach would see itself through it.
    const double reach = (std::max(scene.reGradient, scene.reLaplacian) - 1.0) * l0;
    if (scene.walls == sim::WallModel::Distance)
      if (const std::optional<ThinPart> thin = thinnestPart(mesh, *level, reach, l0)) {
        std::ostringstream message;
        message << m.file << " is " << thin->thickness << " m thick near (" << thin->at.x() << ", "
                << thin->at.y() << ", " << thin->at.z()
                << ") m in the scene, thinner than the distance walls' reach (" << reach
                << " m: the largest radius less l0): the water on its two sides would see each other "
                << "through it; make it thicker or use \"walls\": \"particles\"";
        throw sim::InputError(scene.file, "/meshes/" + std::to_string(k) + "/file", message.str());
      }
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
