#include "mpscave/sim/ParticleOutput.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "mpscave/sim/Errors.hpp"

namespace mpscave::sim {
namespace {

std::string base64(const std::uint8_t* data, std::size_t size) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t b0 = data[i], b1 = i + 1 < size ? data[i + 1] : 0,
                        b2 = i + 2 < size ? data[i + 2] : 0;
    const std::uint32_t triple = (b0 << 16) | (b1 << 8) | b2;
    out += table[(triple >> 18) & 63];
    out += table[(triple >> 12) & 63];
    out += i + 1 < size ? table[(triple >> 6) & 63] : '=';
    out += i + 2 < size ? table[triple & 63] : '=';
  }
  return out;
}

/// VTK "binary" inline data: a UInt32 byte count, then the bytes, base64-encoded together.
template <class T>
std::string encode(const std::vector<T>& values) {
  const auto bytes = static_cast<std::uint32_t>(values.size() * sizeof(T));
  std::vector<std::uint8_t> buffer(sizeof(bytes) + bytes);
  std::memcpy(buffer.data(), &bytes, sizeof(bytes));
  if (bytes) std::memcpy(buffer.data() + sizeof(bytes), values.data(), bytes);
  return base64(buffer.data(), buffer.size());
}

template <class T>
void dataArray(std::ostringstream& out, const char* type, const char* name, int components,
               const std::vector<T>& v) {
  out << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\""
      << components << "\" format=\"binary\">\n          " << encode(v) << "\n        </DataArray>\n";
}

std::vector<float> flatten(const std::vector<Eigen::Vector3f>& v) {
  std::vector<float> out(v.size() * 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int a = 0; a < 3; ++a) out[3 * i + a] = v[i][a];
  return out;
}

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

/// Decodes base64 text, ignoring white space; false on any other character.
bool unbase64(const std::string& text, std::vector<std::uint8_t>& out) {
  out.clear();
  std::uint32_t buffer = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=' || c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    const int v = base64Value(c);
    if (v < 0) return false;
    buffer = (buffer << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((buffer >> bits) & 0xff));
    }
  }
  return true;
}

/// One <DataArray> of a VTU file: its attributes and the text between the tags.
struct VtuArray {
  std::string section;  ///< FieldData, Points, PointData or Cells
  std::string type, name, format, text;
  int components = 1;
};

std::string attribute(const std::string& tag, const std::string& key) {
  const std::string probe = " " + key + "=\"";
  const auto at = tag.find(probe);
  if (at == std::string::npos) return {};
  const auto begin = at + probe.size();
  return tag.substr(begin, tag.find('"', begin) - begin);
}

std::vector<VtuArray> vtuArrays(const std::string& xml) {
  std::vector<VtuArray> arrays;
  static const char* sections[] = {"FieldData", "Points", "PointData", "Cells"};
  std::size_t pos = 0;
  while ((pos = xml.find("<DataArray", pos)) != std::string::npos) {
    VtuArray a;
    std::size_t best = 0;
    for (const char* sec : sections) {  // the innermost section opened before this array
      const auto open = xml.rfind(std::string("<") + sec, pos);
      if (open != std::string::npos && open >= best) {
        best = open;
        a.section = sec;
      }
    }
    const auto tagEnd = xml.find('>', pos);
    const auto close = xml.find("</DataArray>", tagEnd);
    if (tagEnd == std::string::npos || close == std::string::npos) break;
    const std::string tag = xml.substr(pos, tagEnd - pos);
    a.type = attribute(tag, "type");
    a.name = attribute(tag, "Name");
    a.format = attribute(tag, "format");
    const std::string comps = attribute(tag, "NumberOfComponents");
    a.components = comps.empty() ? 1 : std::atoi(comps.c_str());
    a.text = xml.substr(tagEnd + 1, close - tagEnd - 1);
    arrays.push_back(std::move(a));
    pos = close;
  }
  return arrays;
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw std::runtime_error("writing " + tmp + " failed: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

std::string toVtu(const Snapshot& s) {
  const std::size_t n = s.size();
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
      << "<!-- mpscave particles: t = " << std::setprecision(10) << s.time << " s, step " << s.step
      << " -->\n"
      << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt32\">\n"
      << "  <UnstructuredGrid>\n"
      << "    <FieldData>\n"
      << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
      << s.time << "</DataArray>\n"
      << "      <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">" << s.step
      << "</DataArray>\n"
      << "      <DataArray type=\"Float64\" Name=\"L0\" NumberOfTuples=\"1\" format=\"ascii\">" << s.l0
      << "</DataArray>\n"
      << "      <DataArray type=\"Int32\" Name=\"Dimension\" NumberOfTuples=\"1\" format=\"ascii\">"
      << s.dimension << "</DataArray>\n"
      << "    </FieldData>\n"
      << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n << "\">\n"
      << "      <Points>\n";
  dataArray(out, "Float32", "position", 3, flatten(s.positions));
  out << "      </Points>\n      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n";
  dataArray(out, "Float32", "velocity", 3, flatten(s.velocities));
  for (const auto& [name, values] : s.fields) dataArray(out, "Float32", name.c_str(), 1, values);
  std::vector<std::int32_t> type(n);
  for (std::size_t i = 0; i < n; ++i) type[i] = static_cast<std::int32_t>(s.types[i]);
  dataArray(out, "Int32", "type", 1, type);
  out << "      </PointData>\n      <Cells>\n";
  std::vector<std::int32_t> connectivity(n), offsets(n);
  std::vector<std::uint8_t> cellTypes(n, 1);  // VTK_VERTEX
  for (std::size_t i = 0; i < n; ++i) {
    connectivity[i] = static_cast<std::int32_t>(i);
    offsets[i] = static_cast<std::int32_t>(i + 1);
  }
  dataArray(out, "Int32", "connectivity", 1, connectivity);
  dataArray(out, "Int32", "offsets", 1, offsets);
  dataArray(out, "UInt8", "types", 1, cellTypes);
  out << "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return out.str();
}

Snapshot readVtu(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open particle file (missing or unreadable)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string xml = buffer.str();
  if (xml.find("<VTKFile type=\"UnstructuredGrid\"") == std::string::npos)
    throw InputError(path, "", "not a VTK XML UnstructuredGrid (.vtu) file");
  if (xml.find("header_type=\"UInt32\"") == std::string::npos ||
      xml.find("<AppendedData") != std::string::npos)
    throw InputError(path, "",
                     "only mpscave's own .vtu files (inline binary arrays, UInt32 headers) can be read");
  const auto pieceAt = xml.find("NumberOfPoints=\"");
  if (pieceAt == std::string::npos) throw InputError(path, "", "no <Piece NumberOfPoints=...>");
  const std::size_t n = std::strtoull(xml.c_str() + pieceAt + 16, nullptr, 10);

  Snapshot s;
  s.positions.resize(n, Eigen::Vector3f::Zero());
  s.velocities.resize(n, Eigen::Vector3f::Zero());
  s.types.resize(n, ParticleType::Fluid);
  bool havePositions = false, haveTypes = false, haveL0 = false, haveDimension = false;
  std::vector<std::uint8_t> bytes;
  for (const VtuArray& a : vtuArrays(xml)) {
    const std::string where = a.section + "/" + a.name;
    if (a.section == "FieldData") {
      const double value = std::strtod(a.text.c_str(), nullptr);
      if (a.name == "TimeValue") s.time = value;
      if (a.name == "Step") s.step = static_cast<std::int64_t>(value);
      if (a.name == "L0") s.l0 = value, haveL0 = true;
      if (a.name == "Dimension") s.dimension = static_cast<int>(value), haveDimension = true;
      continue;
    }
    if (a.section != "Points" && a.section != "PointData") continue;
    if (a.format != "binary")
      throw InputError(path, where, "expected format=\"binary\", got \"" + a.format + "\"");
    if (!unbase64(a.text, bytes) || bytes.size() < 4) throw InputError(path, where, "damaged base64 data");
    std::uint32_t size = 0;
    std::memcpy(&size, bytes.data(), 4);
    const std::size_t elementSize = a.type == "Float32" || a.type == "Int32" ? 4 : a.type == "UInt8" ? 1 : 0;
    if (elementSize == 0) throw InputError(path, where, "unsupported array type " + a.type);
    const std::size_t expected = n * static_cast<std::size_t>(a.components) * elementSize;
    if (size != expected || bytes.size() < 4 + expected)
      throw InputError(path, where,
                       "holds " + std::to_string(bytes.size() - 4) + " bytes, expected " +
                           std::to_string(expected) + " for " + std::to_string(n) +
                           " particles (truncated or damaged)");
    const std::uint8_t* data = bytes.data() + 4;
    auto floats = [&](std::size_t i) {
      float f;
      std::memcpy(&f, data + 4 * i, 4);
      return f;
    };
    if ((a.name == "position" || a.name == "velocity") && a.components == 3 && a.type == "Float32") {
      auto& target = a.name == "position" ? s.positions : s.velocities;
      for (std::size_t i = 0; i < n; ++i) target[i] = {floats(3 * i), floats(3 * i + 1), floats(3 * i + 2)};
      havePositions = havePositions || a.name == "position";
    } else if (a.name == "type" && a.type == "Int32") {
      for (std::size_t i = 0; i < n; ++i) {
        std::int32_t t;
        std::memcpy(&t, data + 4 * i, 4);
        if (t < 0 || t > 2)
          throw InputError(path, where,
                           "particle " + std::to_string(i) + " has unknown type " + std::to_string(t));
        s.types[i] = static_cast<ParticleType>(t);
      }
      haveTypes = true;
    } else if (a.type == "Float32" && a.components == 1) {
      auto& field = s.fields[a.name];
      field.resize(n);
      for (std::size_t i = 0; i < n; ++i) field[i] = floats(i);
    }
  }
  if (!havePositions) throw InputError(path, "Points/position", "missing particle positions");
  if (!haveTypes) throw InputError(path, "PointData/type", "missing particle types");
  if (!haveL0 || !haveDimension)
    throw InputError(path, "FieldData",
                     "missing L0 or Dimension (written by an mpscave older than the surface tools)");
  return s;
}

OutputSeries::OutputSeries(std::string directory) : dir_(std::move(directory)), csv_(diagnosticsHeader()) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("cannot create output folder " + dir_ + ": " + ec.message());
}

const char* OutputSeries::diagnosticsHeader() {
  return "time,dt,step,solver_iterations,solver_residual,fluid_particles,volume,kinetic_energy,front_x,max_"
         "speed\n";
}

void OutputSeries::write(const Snapshot& snapshot, const Diagnostics& d, const StepReport& last) {
  char name[64];
  std::snprintf(name, sizeof(name), "particles_%05zu.vtu", times_.size());
  writeFileAtomically(dir_ + "/" + name, toVtu(snapshot));
  times_.push_back(snapshot.time);
  files_.push_back(name);

  std::ostringstream row;
  row << std::setprecision(9) << d.time << ',' << last.dt << ',' << last.step << ',' << last.solverIterations
      << ',' << last.solverResidual << ',' << d.fluidParticles << ',' << d.volume << ',' << d.kineticEnergy
      << ',' << d.frontX << ',' << d.maxSpeed << '\n';
  csv_ += row.str();
  writeFileAtomically(dir_ + "/diagnostics.csv", csv_);
  if (!d.bodies.empty()) {
    if (bodiesCsv_.empty()) bodiesCsv_ = "time,body,x,y,z,vx,vy,vz,fx,fy,fz\n";
    std::ostringstream rows;
    rows << std::setprecision(9);
    for (const BodyState& b : d.bodies)
      rows << d.time << ',' << b.name << ',' << b.centre.x() << ',' << b.centre.y() << ',' << b.centre.z()
           << ',' << b.velocity.x() << ',' << b.velocity.y() << ',' << b.velocity.z() << ',' << b.force.x()
           << ',' << b.force.y() << ',' << b.force.z() << '\n';
    bodiesCsv_ += rows.str();
    writeFileAtomically(dir_ + "/bodies.csv", bodiesCsv_);
  }

  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n  <Collection>\n";
  for (std::size_t i = 0; i < files_.size(); ++i)
    pvd << "    <DataSet timestep=\"" << std::setprecision(10) << times_[i] << "\" file=\"" << files_[i]
        << "\"/>\n";
  pvd << "  </Collection>\n</VTKFile>\n";
  writeFileAtomically(dir_ + "/particles.pvd", pvd.str());
}

}  // namespace mpscave::sim
