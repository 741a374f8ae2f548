#pragma once
// Static scene meshes from files through assimp (OBJ, glTF/GLB, PLY, STL, and what else assimp reads).

#include <string>

#include "mpscave/render/Renderer.hpp"

namespace mpscave::render {

enum class UpAxis { Y, Z };

struct ImportOptions {
  double scale = 1.0;         ///< file units to metres (e.g. 0.001 for millimetres)
  UpAxis fileUp = UpAxis::Y;  ///< the file's up axis (glTF is always y-up); converted to `sceneUp`
  UpAxis sceneUp = UpAxis::Z;
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();  ///< m, after scaling and rotation
  Eigen::Vector3f colour{0.7f, 0.7f, 0.7f};               ///< used when the file has no diffuse colour
};

/// All meshes of the file, merged, with the file's first diffuse colour. Throws MeshFileError
/// (TriangleMesh.hpp) naming the file and assimp's message.
SceneMesh importMesh(const std::string& path, const ImportOptions& options = {});

}  // namespace mpscave::render
