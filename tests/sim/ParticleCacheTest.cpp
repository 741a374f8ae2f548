// The particle cache (bake/play): frames round-trip exactly; a truncated or damaged file is reported and
// the frames before the damage still read.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/ParticleCache.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;
namespace fs = std::filesystem;

namespace {

std::vector<Snapshot> bakeFrames(const std::string& path, int count) {
  Scene scene = test::shippedScene("hydrostatic_2d.json");
  scene.l0 = 0.025;
  auto sim = Simulation::create(scene);
  CacheHeader h;
  const Snapshot first = sim->snapshot();
  h.dimension = first.dimension;
  h.l0 = first.l0;
  h.types = first.types;
  h.metadata = R"({"scene": "hydrostatic_2d.json"})";
  ParticleCacheWriter writer(path, h);
  std::vector<Snapshot> frames;
  for (int k = 0; k < count; ++k) {
    if (k > 0)
      for (int s = 0; s < 5; ++s) sim->step();
    frames.push_back(sim->snapshot());
    writer.add(frames.back(), k == 1 ? std::string("a blob for frame 1") : std::string());
  }
  return frames;
}

std::string bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

TEST(ParticleCache, FramesRoundTripExactly) {
  const std::string path = (fs::temp_directory_path() / "mpscave_cache_roundtrip.mpscache").string();
  const auto frames = bakeFrames(path, 4);
  ParticleCacheReader reader(path);
  EXPECT_TRUE(reader.problem().empty()) << reader.problem();
  ASSERT_EQ(reader.frames(), 4u);
  EXPECT_NE(reader.header().metadata.find("hydrostatic_2d.json"), std::string::npos);
  for (std::size_t k = 0; k < 4; ++k) {
    const CacheFrame f = reader.read(k);
    EXPECT_DOUBLE_EQ(f.snapshot.time, frames[k].time);
    EXPECT_EQ(f.snapshot.step, frames[k].step);
    ASSERT_EQ(f.snapshot.size(), frames[k].size());
    for (std::size_t i = 0; i < f.snapshot.size(); ++i) {
      ASSERT_EQ(f.snapshot.positions[i], frames[k].positions[i]);
      ASSERT_EQ(f.snapshot.velocities[i], frames[k].velocities[i]);
      ASSERT_EQ(f.snapshot.fields.at("pressure")[i], frames[k].fields.at("pressure")[i]);
      ASSERT_EQ(f.snapshot.types[i], frames[k].types[i]);
    }
    EXPECT_EQ(f.extra, k == 1 ? "a blob for frame 1" : "");
  }
}

TEST(ParticleCache, TruncatedAndDamagedFilesKeepTheFramesBefore) {
  const std::string path = (fs::temp_directory_path() / "mpscave_cache_damage.mpscache").string();
  bakeFrames(path, 4);
  const std::string whole = bytesOf(path);
  ParticleCacheReader sound(path);
  // Cut anywhere after the header: the frames wholly before the cut remain, the rest is "truncated".
  std::size_t lastCount = 4;
  for (std::size_t cut = whole.size() - 1; cut > whole.size() / 3; cut -= whole.size() / 17) {
    const std::string cutPath = path + ".cut";
    std::ofstream(cutPath, std::ios::binary) << whole.substr(0, cut);
    ParticleCacheReader r(cutPath);
    EXPECT_NE(r.problem().find("truncated in frame " + std::to_string(r.frames())), std::string::npos) << r.problem();
    EXPECT_LE(r.frames(), lastCount);
    lastCount = r.frames();
    for (std::size_t k = 0; k < r.frames(); ++k) EXPECT_EQ(r.read(k).snapshot.time, sound.time(k));
  }
  // A flipped byte inside frame 2's data: frames 0 and 1 remain, frame 2 is reported damaged.
  std::string bad = whole;
  const std::size_t inFrame2 = whole.size() * 5 / 8;
  bad[inFrame2] = static_cast<char>(bad[inFrame2] ^ 0x5a);
  std::ofstream(path + ".bad", std::ios::binary) << bad;
  ParticleCacheReader r(path + ".bad");
  EXPECT_NE(r.problem().find("is damaged"), std::string::npos) << r.problem();
  EXPECT_GE(r.frames(), 1u);
  EXPECT_LT(r.frames(), 4u);
  // Not a cache at all.
  std::ofstream(path + ".txt") << "hello";
  EXPECT_THROW(ParticleCacheReader(path + ".txt"), InputError);
}

TEST(ParticleCache, DamagedHeadersAndImpossibleSizesAreRefused) {
  const std::string path = (fs::temp_directory_path() / "mpscave_cache_sizes.mpscache").string();
  bakeFrames(path, 2);
  const std::string whole = bytesOf(path);
  std::uint32_t jsonBytes = 0;
  std::memcpy(&jsonBytes, whole.data() + 12, 4);
  const std::string json = whole.substr(16, jsonBytes);
  // The header's JSON replaced (same layout otherwise): the reader's message for each.
  auto withHeader = [&](const std::string& key, const std::string& value) {
    const std::size_t at = json.find("\"" + key + "\":");
    const std::size_t end = json.find_first_of(",}", at);
    const std::string edited = json.substr(0, at) + "\"" + key + "\":" + value + json.substr(end);
    std::string file = whole.substr(0, 12);
    const auto n = static_cast<std::uint32_t>(edited.size());
    file.append(reinterpret_cast<const char*>(&n), 4);
    return file + edited + whole.substr(16 + jsonBytes);
  };
  auto refusal = [&](const std::string& bytes) {
    std::ofstream(path + ".bad", std::ios::binary) << bytes;
    try {
      ParticleCacheReader r(path + ".bad");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(read)");
  };
  EXPECT_NE(refusal(withHeader("dimension", "5")).find("damaged header: dimension 5"), std::string::npos);
  EXPECT_NE(refusal(withHeader("l0", "-1")).find("damaged header: l0"), std::string::npos);
  // A particle count near 2^64 (its byte range would wrap around): truncated, not a huge allocation.
  EXPECT_NE(refusal(withHeader("particles", "18446744073709551615")).find("truncated in its particle types"),
            std::string::npos);

  // Frame 0 claiming 2^32 - 29 raw bytes from its few packed ones: refused as read, not allocated.
  std::size_t particles = 0;
  {
    ParticleCacheReader sound(path);
    particles = sound.header().types.size();
    ASSERT_EQ(sound.frames(), 2u);
  }
  const std::size_t frame0 = 16 + jsonBytes + particles;
  ASSERT_EQ(whole.substr(frame0, 4), "FRME");
  std::string big = whole;
  const std::uint32_t huge = 0xffffffffu / 29 * 29;
  std::memcpy(big.data() + frame0 + 24, &huge, 4);
  std::ofstream(path + ".big", std::ios::binary) << big;
  ParticleCacheReader r(path + ".big");
  EXPECT_EQ(r.frames(), 0u);
  EXPECT_NE(r.problem().find("frame 0 is damaged: wrong size"), std::string::npos) << r.problem();
  // Frame 1's time not a number: frame 0 remains.
  std::string nan = whole;
  const double notANumber = std::numeric_limits<double>::quiet_NaN();
  const std::size_t frame1 = frame0 + 36 + [&] {
    std::uint32_t packed = 0, blob = 0;
    std::memcpy(&packed, whole.data() + frame0 + 28, 4);
    std::memcpy(&blob, whole.data() + frame0 + 36 + packed, 4);
    return packed + 8 + blob;
  }();
  ASSERT_EQ(whole.substr(frame1, 4), "FRME");
  std::memcpy(nan.data() + frame1 + 8, &notANumber, 8);
  std::ofstream(path + ".nan", std::ios::binary) << nan;
  ParticleCacheReader n(path + ".nan");
  EXPECT_EQ(n.frames(), 1u);
  EXPECT_NE(n.problem().find("frame 1 is damaged: its time is not finite"), std::string::npos)
      << n.problem();
}

TEST(ParticleCache, FramesOfAnInflowSceneKeepTheirCountsAndTypes) {
  // Water enters through an inflow and leaves through an outflow: each frame has its own particles.
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
    "time": {"end": 0.3, "max_dt": 0.004}, "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0], "max": [0.6, 0.3], "open": ["top", "right"], "wall_layers": 2, "dummy_layers": 1},
    "inflow": [{"min": [0.0, 0.0], "max": [0.06, 0.1], "velocity": [1.0, 0]}],
    "outflow": [{"min": [0.4, -0.1], "max": [0.7, 0.4]}],
    "domain": {"min": [-0.1, -0.1], "max": [0.7, 0.4]}
  })",
                                 "inflow.json");
  auto sim = Simulation::create(scene);
  const std::string path = (fs::temp_directory_path() / "mpscave_cache_inflow.mpscache").string();
  CacheHeader h;
  const Snapshot first = sim->snapshot();
  h.dimension = 2;
  h.l0 = 0.02;
  h.types = first.types;
  std::vector<Snapshot> frames;
  {
    ParticleCacheWriter writer(path, h);
    for (int k = 0; k < 6; ++k) {
      while (sim->time() < 0.05 * k - 1e-12) sim->step(0.05 * k - sim->time());
      frames.push_back(sim->snapshot());
      writer.add(frames.back());
    }
  }
  ASSERT_GT(frames.back().size(), frames.front().size());
  ParticleCacheReader reader(path);
  EXPECT_TRUE(reader.problem().empty()) << reader.problem();
  ASSERT_EQ(reader.frames(), frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Snapshot s = reader.read(k).snapshot;
    ASSERT_EQ(s.size(), frames[k].size()) << "frame " << k;
    EXPECT_EQ(s.types, frames[k].types) << "frame " << k;
    EXPECT_EQ(s.positions, frames[k].positions) << "frame " << k;
  }
}
