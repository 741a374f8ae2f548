// Mesh files: PLY round trip, OBJ contents, unknown extensions; static meshes through assimp.

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <fstream>
#include <sstream>

#include "mpscave/render/MeshImport.hpp"
#include "mpscave/render/TriangleMesh.hpp"

namespace mpscave::render {
namespace {

TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const auto& p : m.positions)
    m.normals.push_back((p - Eigen::Vector3f(0.25f, 0.25f, 0.25f)).normalized());
  m.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  return m;
}

TEST(MeshIo, PlyRoundTrip) {
  const TriangleMesh m = tetrahedron();
  const std::string path = ::testing::TempDir() + "/mpscave_meshio.ply";
  writeMesh(m, path);
  const TriangleMesh r = readPly(path);
  EXPECT_EQ(r.positions, m.positions);
  EXPECT_EQ(r.normals, m.normals);
  EXPECT_EQ(r.indices, m.indices);
}

TEST(MeshIo, ObjHasVerticesNormalsAndOneBasedFaces) {
  const std::string path = ::testing::TempDir() + "/mpscave_meshio.obj";
  writeMesh(tetrahedron(), path);
  std::ifstream in(path);
  std::string line;
  int v = 0, vn = 0, f = 0;
  std::string firstFace;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) ++v;
    if (line.rfind("vn ", 0) == 0) ++vn;
    if (line.rfind("f ", 0) == 0 && f++ == 0) firstFace = line;
  }
  EXPECT_EQ(v, 4);
  EXPECT_EQ(vn, 4);
  EXPECT_EQ(f, 4);
  EXPECT_EQ(firstFace, "f 1//1 3//3 2//2");
}

TEST(MeshIo, UnknownExtensionAndBrokenFilesAreReported) {
  EXPECT_THROW(writeMesh(tetrahedron(), ::testing::TempDir() + "/mesh.stl"), std::invalid_argument);
  const std::string path = ::testing::TempDir() + "/mpscave_meshio_truncated.ply";
  writeMesh(tetrahedron(), path);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  auto errorOf = [&](const std::string& content) {
    std::ofstream(path, std::ios::binary) << content;
    try {
      readPly(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(read)");
  };
  const std::string cut = errorOf(bytes.substr(0, bytes.size() - 20));
  EXPECT_NE(cut.find("more than the file's"), std::string::npos) << cut;
  EXPECT_NE(cut.find("truncated or damaged"), std::string::npos) << cut;
  // A damaged count is refused before anything is allocated for it (it threw std::length_error, which
  // the command line reported as "vector::_M_default_append").
  const auto faces = bytes.find("element face 4");
  ASSERT_NE(faces, std::string::npos);
  const std::string huge = errorOf(std::string(bytes).replace(faces, 14, "element face 5000000000000"));
  EXPECT_NE(huge.find("5000000000000 faces, more than the file's"), std::string::npos) << huge;
  const std::string overflow =
      errorOf(std::string(bytes).replace(faces, 14, "element face 99999999999999999999999"));
  EXPECT_NE(overflow.find("bad element line"), std::string::npos) << overflow;
  // ASCII: a face list that ends early.
  const std::string ascii = errorOf(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
      "3 0 1                   \n");
  EXPECT_NE(ascii.find("ends before its 2 faces"), std::string::npos) << ascii;
}

}  // namespace
}  // namespace mpscave::render

namespace mpscave::render {
namespace {

// Static meshes through assimp: units and up axis are applied, normals kept outward.
TEST(MeshImport, ObjAndPlyWithScaleAndUpAxis) {
  const TriangleMesh box = boxMesh({0, 0, 0}, {1000, 2000, 3000});  // millimetres, y up in the file
  for (const char* ext : {".obj", ".ply"}) {
    const std::string path = ::testing::TempDir() + "/mpscave_import" + ext;
    writeMesh(box, path);
    ImportOptions o;
    o.scale = 0.001;
    o.fileUp = UpAxis::Y;
    o.sceneUp = UpAxis::Z;
    o.translation = {0.5f, 0.0f, 0.0f};
    const SceneMesh m = importMesh(path, o);
    ASSERT_EQ(m.mesh.triangleCount(), 12u) << ext;
    Eigen::Vector3f lo = m.mesh.positions[0], hi = lo;
    for (const auto& p : m.mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    // File (x, y, z) -> scene (x, -z, y): 1 m wide, 3 m deep (negative y), 2 m high (z up).
    EXPECT_TRUE(lo.isApprox(Eigen::Vector3f(0.5f, -3.0f, 0.0f), 1e-5f)) << ext << " " << lo.transpose();
    EXPECT_TRUE(hi.isApprox(Eigen::Vector3f(1.5f, 0.0f, 2.0f), 1e-5f)) << ext << " " << hi.transpose();
    EXPECT_GT(enclosedVolume(m.mesh), 0.0) << ext << ": faces wind inward after the axis change";
    EXPECT_NEAR(enclosedVolume(m.mesh), 6.0, 1e-3) << ext;
  }
  EXPECT_THROW(importMesh(::testing::TempDir() + "/missing.obj"), std::runtime_error);
}

}  // namespace
}  // namespace mpscave::render
