// Mesh measures and files: binary PLY (read and written) and OBJ (written).

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/ParticleOutput.hpp"

namespace mpscave::render {
namespace {

template <class T>
void append(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace

bool hasSuffix(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

TriangleMesh boxMesh(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  TriangleMesh m;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = side ? 1.0f : -1.0f;
      const auto base = static_cast<std::uint32_t>(m.positions.size());
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3f p;
        p[axis] = side ? hi[axis] : lo[axis];
        p[u] = (k == 1 || k == 2) ? hi[u] : lo[u];
        p[v] = (k >= 2) ? hi[v] : lo[v];
        m.positions.push_back(p);
        m.normals.push_back(n);
      }
      // (u, v) counter-clockwise seen along +axis; reversed on the low side.
      if (side)
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      else
        m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    }
  return m;
}

TriangleMesh capsuleMesh(float radius, float length, int segments) {
  // Rings from the bottom pole to the top one: a hemisphere's rings at z = -length/2, then the top's at
  // +length/2 (the cylinder is the band between the two equators).
  TriangleMesh m;
  const int rings = segments / 2;  // per hemisphere, pole excluded
  const float pi = 3.14159265358979f;
  auto ring = [&](float polar, float z0) {  // polar angle from +z
    for (int k = 0; k < segments; ++k) {
      const float a = 2.0f * pi * static_cast<float>(k) / static_cast<float>(segments);
      const Eigen::Vector3f n(std::sin(polar) * std::cos(a), std::sin(polar) * std::sin(a), std::cos(polar));
      m.positions.push_back(radius * n + Eigen::Vector3f(0, 0, z0));
      m.normals.push_back(n);
    }
  };
  m.positions.push_back({0, 0, -0.5f * length - radius});
  m.normals.push_back({0, 0, -1});
  for (int r = rings - 1; r >= 0; --r)
    ring(0.5f * pi + 0.5f * pi * static_cast<float>(r) / rings, -0.5f * length);
  for (int r = 0; r < rings; ++r) ring(0.5f * pi - 0.5f * pi * static_cast<float>(r) / rings, 0.5f * length);
  m.positions.push_back({0, 0, 0.5f * length + radius});
  m.normals.push_back({0, 0, 1});
  const auto n = static_cast<std::uint32_t>(segments);
  const auto top = static_cast<std::uint32_t>(m.positions.size() - 1);
  const std::uint32_t ringCount = 2 * static_cast<std::uint32_t>(rings);
  for (std::uint32_t k = 0; k < n; ++k) {  // bottom cap fan (seen from below: counter-clockwise)
    m.indices.insert(m.indices.end(), {0u, 1 + (k + 1) % n, 1 + k});
  }
  for (std::uint32_t r = 0; r + 1 < ringCount; ++r)
    for (std::uint32_t k = 0; k < n; ++k) {
      const std::uint32_t a = 1 + r * n + k, b = 1 + r * n + (k + 1) % n;
      const std::uint32_t c = a + n, d = b + n;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  const std::uint32_t last = 1 + (ringCount - 1) * n;
  for (std::uint32_t k = 0; k < n; ++k)
    m.indices.insert(m.indices.end(), {top, last + k, last + (k + 1) % n});
  return m;
}

double enclosedVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (std::size_t t = 0; t < m.triangleCount(); ++t) {
    const Eigen::Vector3d a = m.positions[m.indices[3 * t]].cast<double>();
    const Eigen::Vector3d b = m.positions[m.indices[3 * t + 1]].cast<double>();
    const Eigen::Vector3d c = m.positions[m.indices[3 * t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

TopologyDefects topologyDefects(const TriangleMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t t = 0; t < m.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) ++directed[{m.indices[3 * t + k], m.indices[3 * t + (k + 1) % 3]}];
  TopologyDefects d;
  for (const auto& [edge, count] : directed) {
    if (count > 1) ++d.inconsistentEdges;
    const auto reverse = directed.find({edge.second, edge.first});
    if (reverse == directed.end() || reverse->second != count) ++d.openEdges;
  }
  return d;
}

TopologyDefects solidTopologyDefects(const TriangleMesh& m, Eigen::Vector3f* openEdgeAt) {
  // Each position's first vertex stands for all vertices there.
  std::map<std::array<float, 3>, std::uint32_t> first;
  std::vector<std::uint32_t> welded(m.positions.size());
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    const Eigen::Vector3f& p = m.positions[v];
    welded[v] =
        first.emplace(std::array<float, 3>{p.x(), p.y(), p.z()}, static_cast<std::uint32_t>(v)).first->second;
  }
  TriangleMesh w;
  w.indices.reserve(m.indices.size());
  for (std::uint32_t i : m.indices) w.indices.push_back(welded[i]);
  const TopologyDefects d = topologyDefects(w);
  if (openEdgeAt && d.openEdges > 0) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> undirected;
    for (std::size_t t = 0; t < w.triangleCount(); ++t)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = w.indices[3 * t + k], b = w.indices[3 * t + (k + 1) % 3];
        ++undirected[{std::min(a, b), std::max(a, b)}];
      }
    for (const auto& [edge, count] : undirected)
      if (count != 2) {
        *openEdgeAt = 0.5f * (m.positions[edge.first] + m.positions[edge.second]);
        break;
      }
  }
  return d;
}

void writePly(const TriangleMesh& mesh, const std::string& path) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment mpscave water surface\n"
         << "element vertex " << mesh.vertexCount() << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property float nx\nproperty float ny\nproperty float nz\n"
         << "element face " << mesh.triangleCount() << "\n"
         << "property list uchar uint vertex_indices\nend_header\n";
  std::string out = header.str();
  out.reserve(out.size() + mesh.vertexCount() * 24 + mesh.triangleCount() * 13);
  for (std::size_t i = 0; i < mesh.vertexCount(); ++i) {
    for (int a = 0; a < 3; ++a) append(out, mesh.positions[i][a]);
    for (int a = 0; a < 3; ++a) append(out, mesh.normals[i][a]);
  }
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    append(out, std::uint8_t{3});
    for (int k = 0; k < 3; ++k) append(out, mesh.indices[3 * t + k]);
  }
  sim::writeFileAtomically(path, out);
}

void writeObj(const TriangleMesh& mesh, const std::string& path) {
  std::ostringstream out;
  out << "# mpscave water surface: " << mesh.vertexCount() << " vertices, " << mesh.triangleCount()
      << " triangles\n";
  for (const auto& p : mesh.positions) out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const auto& n : mesh.normals) out << "vn " << n.x() << ' ' << n.y() << ' ' << n.z() << '\n';
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    out << 'f';
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.indices[3 * t + k] + 1;
      out << ' ' << v << "//" << v;
    }
    out << '\n';
  }
  sim::writeFileAtomically(path, out.str());
}

void writeMesh(const TriangleMesh& mesh, const std::string& path) {
  if (hasSuffix(path, ".ply"))
    writePly(mesh, path);
  else if (hasSuffix(path, ".obj"))
    writeObj(mesh, path);
  else
    throw std::invalid_argument("cannot write mesh " + path + ": expected a .ply or .obj file name");
}

TriangleMesh readPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MeshFileError(path + ": cannot open mesh file");
  auto fail = [&](const std::string& what) -> void { throw MeshFileError(path + ": " + what); };
  std::string line;
  std::getline(in, line);
  if (line != "ply") fail("not a PLY file");
  bool binary = false;
  std::size_t vertices = 0, faces = 0, vertexProps = 0;
  std::string element;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      std::string kind;
      words >> kind;
      if (kind == "binary_little_endian")
        binary = true;
      else if (kind != "ascii")
        fail("unsupported PLY format " + kind);
    } else if (word == "element") {
      std::size_t count = 0;
      words >> element >> count;
      if (!words) fail("bad element line \"" + line + "\"");
      if (element == "vertex") vertices = count;
      if (element == "face") faces = count;
    } else if (word == "property" && element == "vertex") {
      std::string type;
      words >> type;
      if (type != "float") fail("vertex properties must be float");
      ++vertexProps;
    } else if (word == "end_header") {
      break;
    }
  }
  if (vertexProps != 3 && vertexProps != 6) fail("expected vertex x y z [nx ny nz]");
  // The counts the header gives must fit in what follows it (at least a byte and a separator a number in
  // ASCII, the last separator perhaps missing), before anything is allocated for them: a damaged header
  // must not ask for exabytes.
  const auto body = in.tellg();
  in.seekg(0, std::ios::end);
  const double left = static_cast<double>(in.tellg() - body);
  in.seekg(body);
  const double vertexBytes =
      binary ? 4.0 * static_cast<double>(vertexProps) : 2.0 * static_cast<double>(vertexProps);
  const double faceBytes = binary ? 13.0 : 8.0;
  if (static_cast<double>(vertices) * vertexBytes + static_cast<double>(faces) * faceBytes > left + 1.0)
    fail("the header gives " + std::to_string(vertices) + " vertices and " + std::to_string(faces) +
         " faces, more than the file's " + std::to_string(static_cast<long long>(left)) +
         " bytes after it hold (truncated or damaged)");
  TriangleMesh mesh;
  mesh.positions.resize(vertices);
  mesh.normals.assign(vertices, Eigen::Vector3f::Zero());
  mesh.indices.resize(3 * faces);
  for (std::size_t i = 0; i < vertices; ++i) {
    float v[6] = {0, 0, 0, 0, 0, 0};
    if (binary)
      in.read(reinterpret_cast<char*>(v), static_cast<std::streamsize>(vertexProps * sizeof(float)));
    else
      for (std::size_t k = 0; k < vertexProps; ++k) in >> v[k];
    mesh.positions[i] = {v[0], v[1], v[2]};
    mesh.normals[i] = {v[3], v[4], v[5]};
  }
  for (std::size_t t = 0; t < faces; ++t) {
    std::uint32_t count = 0;
    if (binary) {
      std::uint8_t c = 0;
      in.read(reinterpret_cast<char*>(&c), 1);
      count = c;
    } else {
      in >> count;
    }
    if (!in) fail("file ends before its " + std::to_string(faces) + " faces");
    if (count != 3) fail("face " + std::to_string(t) + " is not a triangle");
    for (int k = 0; k < 3; ++k) {
      std::uint32_t idx = 0;
      if (binary)
        in.read(reinterpret_cast<char*>(&idx), sizeof(idx));
      else
        in >> idx;
      if (idx >= vertices) fail("face " + std::to_string(t) + " names vertex " + std::to_string(idx));
      mesh.indices[3 * t + k] = idx;
    }
  }
  if (!in) fail("file ends before its " + std::to_string(faces) + " faces");
  return mesh;
}

}  // namespace mpscave::render
