// VTU output: well-formed XML naming every field, base64 payloads of the right size; files are
// replaced atomically.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/ParticleOutput.hpp"

using namespace mpscave::sim;

namespace {
Snapshot smallSnapshot() {
  Snapshot s;
  s.time = 0.25;
  s.step = 10;
  s.l0 = 0.004;
  s.dimension = 2;
  for (int i = 0; i < 5; ++i) {
    s.positions.emplace_back(0.1f * i, 0.2f, 0.0f);
    s.velocities.emplace_back(0.0f, -1.0f, 0.0f);
    s.types.push_back(i < 3 ? ParticleType::Fluid : ParticleType::Wall);
  }
  s.fields["pressure"] = {1, 2, 3, 4, 5};
  s.fields["number_density"] = {1, 1, 1, 1, 1};
  s.fields["surface"] = {0, 0, 1, 0, 0};
  return s;
}
}  // namespace

TEST(ParticleOutput, VtuNamesEveryArray) {
  const std::string vtu = toVtu(smallSnapshot());
  EXPECT_EQ(vtu.rfind("<?xml", 0), 0u);
  for (const char* name :
       {"position", "velocity", "pressure", "number_density", "surface", "type", "connectivity"})
    EXPECT_NE(vtu.find(std::string("Name=\"") + name + "\""), std::string::npos) << name;
  EXPECT_NE(vtu.find("NumberOfPoints=\"5\""), std::string::npos);
  EXPECT_NE(vtu.find("</VTKFile>"), std::string::npos);
  // 5 float32 pressures + a 4-byte header = 24 bytes = 32 base64 characters.
  const auto at = vtu.find("Name=\"pressure\"");
  const auto start = vtu.find('\n', at) + 11;
  EXPECT_EQ(vtu.substr(start, vtu.find('\n', start) - start).size(), 32u);
}

TEST(ParticleOutput, VtuReadsBackWhatWasWritten) {
  const Snapshot s = smallSnapshot();
  const auto path = (std::filesystem::temp_directory_path() / "mpscave_roundtrip.vtu").string();
  writeFileAtomically(path, toVtu(s));
  const Snapshot r = readVtu(path);
  EXPECT_EQ(r.time, s.time);
  EXPECT_EQ(r.step, s.step);
  EXPECT_EQ(r.l0, s.l0);
  EXPECT_EQ(r.dimension, s.dimension);
  EXPECT_EQ(r.positions, s.positions);
  EXPECT_EQ(r.velocities, s.velocities);
  EXPECT_EQ(r.types, s.types);
  EXPECT_EQ(r.fields, s.fields);
}

TEST(ParticleOutput, DamagedVtuIsReportedByArray) {
  const auto path = (std::filesystem::temp_directory_path() / "mpscave_damaged.vtu").string();
  std::string vtu = toVtu(smallSnapshot());
  vtu.replace(vtu.find("NumberOfPoints=\"5\""), 17, "NumberOfPoints=\"6\"");
  writeFileAtomically(path, vtu);
  try {
    readVtu(path);
    FAIL() << "a damaged file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("Points/position"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated or damaged"), std::string::npos) << e.what();
  }
  writeFileAtomically(path, "<VTKFile type=\"PolyData\">");
  EXPECT_THROW(readVtu(path), InputError);
  EXPECT_THROW(readVtu(path + ".missing"), InputError);
}

TEST(ParticleOutput, SeriesWritesPvdCsvAndNoTemporaries) {
  const auto dir = std::filesystem::temp_directory_path() / "mpscave_output_test";
  std::filesystem::remove_all(dir);
  OutputSeries series(dir.string());
  Diagnostics d;
  d.time = 0.25;
  d.fluidParticles = 3;
  StepReport r;
  r.step = 10;
  series.write(smallSnapshot(), d, r);
  series.write(smallSnapshot(), d, r);
  EXPECT_TRUE(std::filesystem::exists(dir / "particles_00000.vtu"));
  EXPECT_TRUE(std::filesystem::exists(dir / "particles_00001.vtu"));
  std::ifstream pvd(dir / "particles.pvd");
  std::stringstream text;
  text << pvd.rdbuf();
  EXPECT_NE(text.str().find("particles_00001.vtu"), std::string::npos);
  std::ifstream csv(dir / "diagnostics.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header + "\n", OutputSeries::diagnosticsHeader());
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().extension().string().find("tmp"), std::string::npos) << entry.path();
  std::filesystem::remove_all(dir);
}
