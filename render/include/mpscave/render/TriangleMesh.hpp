#pragma once
// An indexed triangle mesh with per-vertex normals, laid out for GL vertex and index buffers.

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace mpscave::render {

/// Triangles wind counter-clockwise seen from outside (the side the normals point to).
struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;  ///< m
  std::vector<Eigen::Vector3f> normals;    ///< unit, outward; one per position
  std::vector<std::uint32_t> indices;      ///< three per triangle

  std::size_t vertexCount() const { return positions.size(); }
  std::size_t triangleCount() const { return indices.size() / 3; }
  bool empty() const { return indices.empty(); }
};

/// An axis-aligned box with flat outward normals (24 vertices, 12 triangles).
TriangleMesh boxMesh(const Eigen::Vector3f& min, const Eigen::Vector3f& max);

/// A capsule about the origin along z: a cylinder of `length` between two hemispheres of `radius` (a
/// sphere when length is 0), smooth normals, `segments` around.
TriangleMesh capsuleMesh(float radius, float length, int segments = 24);

/// Volume enclosed by a closed mesh (divergence theorem), m^3; positive when faces wind outward.
double enclosedVolume(const TriangleMesh& mesh);

struct TopologyDefects {
  std::size_t openEdges = 0;          ///< edges not shared by exactly two triangles
  std::size_t inconsistentEdges = 0;  ///< edges used twice in the same direction (winding flips)
  bool closedAndConsistent() const { return openEdges == 0 && inconsistentEdges == 0; }
};
TopologyDefects topologyDefects(const TriangleMesh& mesh);
/// The same with the vertices at one position taken as one vertex: a file splits a corner where its faces'
/// normals or texture coordinates differ (a box's 24 vertices), and the solid is closed all the same.
/// `openEdgeAt`, when given and an edge is open, receives one such edge's midpoint (m).
TopologyDefects solidTopologyDefects(const TriangleMesh& mesh, Eigen::Vector3f* openEdgeAt = nullptr);

/// Binary little-endian PLY: float x y z nx ny nz per vertex, uchar/uint face lists. Written atomically.
void writePly(const TriangleMesh& mesh, const std::string& path);

/// Wavefront OBJ with `v`, `vn` and `f a//a b//b c//c` lines. Written atomically.
void writeObj(const TriangleMesh& mesh, const std::string& path);

/// A mesh file that cannot be read (missing, not a mesh, damaged): the message names the file and what is
/// wrong. Bad input, as a scene file's errors are (exit code 2 from the binary).
class MeshFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads a PLY written by writePly (binary little-endian or ASCII, vertex x y z [nx ny nz], triangle
/// faces). Throws MeshFileError naming the file and what is wrong.
TriangleMesh readPly(const std::string& path);

/// True when `path` ends with `suffix` (e.g. ".png"); the one extension check of the commands.
bool hasSuffix(const std::string& path, const std::string& suffix);
/// True for the names writeMesh accepts (.ply, .obj).
inline bool isMeshFileName(const std::string& path) {
  return hasSuffix(path, ".ply") || hasSuffix(path, ".obj");
}

/// Writes by extension: .ply or .obj. Throws std::invalid_argument for any other extension.
void writeMesh(const TriangleMesh& mesh, const std::string& path);

}  // namespace mpscave::render
