// Static scene meshes through assimp: the only translation unit that includes it.

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <stdexcept>

#include "mpscave/render/MeshImport.hpp"
#include "mpscave/render/TriangleMesh.hpp"

namespace mpscave::render {

SceneMesh importMesh(const std::string& path, const ImportOptions& o) {
  Assimp::Importer importer;
  // Pre-transformed: node transforms applied, one mesh per material; normals generated where missing.
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                                                     aiProcess_PreTransformVertices |
                                                     aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || scene->mNumMeshes == 0)
    throw MeshFileError(path + ": cannot import mesh: " +
                        (scene ? std::string("no triangle meshes in the file") : importer.GetErrorString()));
  // File axes to scene axes: y-up files rotate +90 degrees about x into z-up scenes (and back).
  Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();
  if (o.fileUp == UpAxis::Y && o.sceneUp == UpAxis::Z) axes << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  if (o.fileUp == UpAxis::Z && o.sceneUp == UpAxis::Y) axes << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  SceneMesh out;
  out.name = path;
  out.colour = o.colour;
  bool haveColour = false;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const auto base = static_cast<std::uint32_t>(out.mesh.positions.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      out.mesh.positions.push_back(axes * (Eigen::Vector3f(p.x, p.y, p.z) * static_cast<float>(o.scale)) +
                                   o.translation);
      const aiVector3D n = mesh->mNormals ? mesh->mNormals[v] : aiVector3D(0, 0, 1);
      out.mesh.normals.push_back((axes * Eigen::Vector3f(n.x, n.y, n.z)).normalized());
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) out.mesh.indices.push_back(base + face.mIndices[k]);
    }
    aiColor4D diffuse;
    if (!haveColour && mesh->mMaterialIndex < scene->mNumMaterials &&
        scene->mMaterials[mesh->mMaterialIndex]->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == AI_SUCCESS &&
        (diffuse.r != 1.0f || diffuse.g != 1.0f || diffuse.b != 1.0f)) {
      out.colour = {diffuse.r, diffuse.g, diffuse.b};
      haveColour = true;
    }
  }
  if (out.mesh.empty()) throw MeshFileError(path + ": the file holds no triangles");
  return out;
}

}  // namespace mpscave::render
