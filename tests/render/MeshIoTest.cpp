// Mesh files: PLY round trip, OBJ contents, unknown extensions.

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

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
