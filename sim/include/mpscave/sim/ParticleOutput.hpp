#pragma once
// Particle output: ParaView VTK XML (.vtu per output, a .pvd series) and the diagnostics CSV.
// Every file is written to a temporary name and renamed into place, so a failed or interrupted run
// never leaves a half-written file and the last good output stays intact.

#include <fstream>
#include <string>
#include <vector>

#include "mpscave/sim/Simulation.hpp"
#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::sim {

/// Writes `content` to `path` atomically (temporary file, then rename). Throws std::runtime_error.
void writeFileAtomically(const std::string& path, const std::string& content);

/// One snapshot as a VTK XML UnstructuredGrid (vertex cells), base64-encoded binary arrays:
/// position, velocity, pressure, number_density (n/n0), type (0 fluid, 1 wall, 2 dummy), surface; field data
/// TimeValue (s), Step, L0 (m) and Dimension.
std::string toVtu(const Snapshot& snapshot);

/// Reads a snapshot written by toVtu (inline base64 binary arrays, UInt32 headers). Throws InputError naming
/// the file and what is missing or damaged; files of other writers are refused with that reason.
Snapshot readVtu(const std::string& path);

/// Output folder of one run: particles_NNNNN.vtu files, particles.pvd and diagnostics.csv; with kinematic
/// bodies, bodies.csv (time, body, centre, velocity, the water's force on it).
class OutputSeries {
 public:
  explicit OutputSeries(std::string directory);
  /// Writes the snapshot and a diagnostics row, then rewrites the .pvd index.
  void write(const Snapshot& snapshot, const Diagnostics& diagnostics, const StepReport& lastStep);
  std::size_t count() const { return times_.size(); }
  const std::string& directory() const { return dir_; }

  static const char* diagnosticsHeader();

 private:
  std::string dir_;
  std::vector<double> times_;
  std::vector<std::string> files_;
  std::string csv_;
  std::string bodiesCsv_;
};

}  // namespace mpscave::sim
