#include "mpscave/sim/ParticleOutput.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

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

  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n  <Collection>\n";
  for (std::size_t i = 0; i < files_.size(); ++i)
    pvd << "    <DataSet timestep=\"" << std::setprecision(10) << times_[i] << "\" file=\"" << files_[i]
        << "\"/>\n";
  pvd << "  </Collection>\n</VTKFile>\n";
  writeFileAtomically(dir_ + "/particles.pvd", pvd.str());
}

}  // namespace mpscave::sim
