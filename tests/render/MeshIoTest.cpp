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
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 20);
  try {
    readPly(path);
    FAIL() << "a truncated PLY was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ends before"), std::string::npos) << e.what();
  }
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
