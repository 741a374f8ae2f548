#pragma once
// A scene's solids beyond boxes: its meshes, read through the render layer (assimp) and turned into
// signed-distance shapes (OpenVDB level sets) for the simulation, and the static meshes the display draws.
// app/ is the one layer that knows both the simulation and the render layer, so the two meet here.

#include <memory>
#include <vector>

#include "mpscave/render/Renderer.hpp"
#include "mpscave/sim/Simulation.hpp"

namespace mpscave::app {

struct SceneGeometry {
  std::vector<sim::SolidShape> solids;      ///< one per scene mesh, for Simulation::create
  std::vector<render::SceneMesh> statics;   ///< drawn: the tank's floor, obstacles, meshes (3D scenes)
};

/// Reads the scene's meshes and builds their level sets (voxel l0/2). Throws sim::InputError naming the
/// scene file and /meshes/N for a mesh that cannot be read, is not closed or encloses no volume, and with
/// distance walls for one with a part thinner than their reach.
SceneGeometry loadSceneGeometry(const sim::Scene& scene);

/// A kinematic body's mesh about its centre (3D; a capsule along z), in its display colour.
render::SceneMesh bodyMesh(const sim::Body& body);

/// Only what the display draws (no level sets): for playing a baked cache.
std::vector<render::SceneMesh> sceneStatics(const sim::Scene& scene);

/// The simulation of a scene with its meshes as solids.
std::unique_ptr<sim::Simulation> createSimulation(const sim::Scene& scene, const SceneGeometry& geometry);
std::unique_ptr<sim::Simulation> createSimulation(const sim::Scene& scene);

}  // namespace mpscave::app
