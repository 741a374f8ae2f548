// `mpscave simulate`: bad input gives a message naming the file and place, exit code 2 and no output;
// a run writes the VTU series, diagnostics and summary; a failing run exits 4 with its outputs intact.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include "RunBinary.hpp"
#include "mpscave/sim/ParticleCache.hpp"
#include "mpscave/sim/ParticleOutput.hpp"

namespace fs = std::filesystem;

namespace {

using mpscave::test::Result;
using mpscave::test::run;

class SimulateCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mpscave_app_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string writeScene(const std::string& text) {
    const auto path = dir_ / "scene.json";
    std::ofstream(path) << text;
    return path.string();
  }
  fs::path dir_;
};

const char* kTiny = R"({
  "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
  "time": {"end": 0.05, "output_interval": 0.025},
  "tank": {"min": [0, 0], "max": [0.2, 0.2]},
  "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]
})";

std::string readText(const fs::path& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

/// The integer after "key": in a JSON text (pretty-printed or compact), or -1 (and a failure) without one.
long jsonCount(const std::string& text, const std::string& key) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(text, m, std::regex("\"" + key + "\": ?(\\d+)"))) << key << " in " << text;
  return m.empty() ? -1L : std::stol(m[1].str());
}

}  // namespace

TEST_F(SimulateCommand, BadSceneFilesExitWithCode2AndWriteNothing) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "time": {"end": 1, "speed": 2},
          "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]})",
       "/time/speed"},
      {R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": "fine", "time": {"end": 1},
          "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]})",
       "/l0"},
      {R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "time": {"end": -1},
          "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]})",
       "/time/end"},
      {R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "time": {"end": 1},
          "tank": {"min": [0, 0], "max": [0.2, 0.2]}, "fluid": [{"min": [0, 0], "max": [0.3, 0.1]}]})",
       "/fluid/0"},
      {R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "time": {"end": 1},
          "obstacles": [{"min": [0.05, 0.05], "max": [0.2, 0.2]}], "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]})",
       "/fluid/0"},
      // Too fine for the simulator: rejected at once, not after hours of lattice loops.
      {R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 1e-7, "time": {"end": 1},
          "tank": {"min": [0, 0], "max": [0.2, 0.2]}, "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]})",
       "/l0"},
  };
  for (const auto& [text, pointer] : cases) {
    const std::string scene = writeScene(text);
    const auto out = dir_ / "out";
    const Result r = run("simulate " + scene + " --out " + out.string() + " --quiet");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(scene), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("at " + pointer), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "no output may be written for bad input";
  }
}

TEST_F(SimulateCommand, MissingFileAndBadArguments) {
  Result r = run("simulate " + (dir_ / "nope.json").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("nope.json"), std::string::npos);
  r = run("simulate");
  EXPECT_EQ(r.code, 2);
  r = run("simulate " + writeScene(kTiny) + " --out " + (dir_ / "out").string() + " --threads 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--threads: must be greater than 0, got 0"), std::string::npos) << r.output;
  r = run("simulate " + writeScene(kTiny) + " --out " + (dir_ / "out").string() + " --until -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--until: must be at least 0, got -1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(SimulateCommand, WritesSeriesDiagnosticsAndSummary) {
  const auto out = dir_ / "out";
  const Result r = run("simulate " + writeScene(kTiny) + " --out " + out.string() + " --threads 1");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f :
       {"particles_00000.vtu", "particles_00002.vtu", "particles.pvd", "diagnostics.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream summary(out / "summary.json");
  std::stringstream text;
  text << summary.rdbuf();
  EXPECT_NE(text.str().find("\"status\": \"completed\""), std::string::npos) << text.str();
  // Not a terminal: plain progress lines, no carriage returns.
  EXPECT_EQ(r.output.find('\r'), std::string::npos);
  EXPECT_NE(r.output.find("done:"), std::string::npos);
}

// A scene that fills through an inflow and drains through an outflow: the summary gives the fluid
// particles at the start (none), at the end (as the last diagnostics row) and the most.
TEST_F(SimulateCommand, SummaryCountsTheFluidAtTheStartTheEndAndTheMost) {
  const char* channel = R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
    "time": {"end": 0.5, "output_interval": 0.1, "max_dt": 0.005},
    "pressure": {"tolerance": 1e-4},
    "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0], "max": [0.6, 0.3], "open": ["top", "right"], "wall_layers": 2, "dummy_layers": 1},
    "inflow": [{"min": [0.0, 0.0], "max": [0.06, 0.1], "velocity": [1.0, 0], "end": 0.2}],
    "outflow": [{"min": [0.3, -0.06], "max": [0.7, 0.36]}],
    "domain": {"min": [-0.06, -0.06], "max": [0.7, 0.36]}
  })";
  const auto out = dir_ / "out";
  const Result r = run("simulate " + writeScene(channel) + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string summary = readText(out / "summary.json");
  auto count = [&](const std::string& key) { return jsonCount(summary, key); };
  std::ifstream csv(out / "diagnostics.csv");
  std::string line, last;
  while (std::getline(csv, line))
    if (!line.empty()) last = line;
  std::stringstream row(last);
  std::string field;
  for (int column = 0; column <= 5; ++column) std::getline(row, field, ',');  // fluid_particles
  EXPECT_EQ(count("initial_fluid_particles"), 0);
  EXPECT_EQ(count("fluid_particles"), std::stol(field)) << last;
  EXPECT_GT(count("max_fluid_particles"), count("fluid_particles"));  // the outflow drained some
}

TEST_F(SimulateCommand, FailureExitsWith4AndKeepsEarlierOutputs) {
  std::string text = kTiny;
  text.replace(text.find("\"end\": 0.05"), 11, "\"end\": 2, \"step\": \"fixed\", \"dt\": 0.05");
  const auto out = dir_ / "out";
  const Result r = run("simulate " + writeScene(text) + " --out " + out.string() + " --quiet");
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("simulation failed at step"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out / "particles_00000.vtu"));
  std::ifstream summary(out / "summary.json");
  std::stringstream s;
  s << summary.rdbuf();
  EXPECT_NE(s.str().find("\"status\": \"failed\""), std::string::npos);
}

// `simulate --surface` writes a mesh beside every particle file; `mpscave surface` meshes one snapshot.
TEST_F(SimulateCommand, SurfaceMeshesForEveryOutputAndFromASnapshot) {
  const std::string scene = writeScene(kTiny);
  const Result r = run("simulate " + scene + " --out " + (dir_ / "out").string() + " --quiet --surface");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name : {"surface_00000.ply", "surface_00001.ply", "surface_00002.ply"}) {
    std::ifstream in(dir_ / "out" / name);
    std::string magic;
    std::getline(in, magic);
    EXPECT_EQ(magic, "ply") << name;
  }
  std::stringstream summary;
  summary << std::ifstream(dir_ / "out" / "summary.json").rdbuf();
  EXPECT_NE(summary.str().find("\"surface\""), std::string::npos);

  const std::string vtu = (dir_ / "out" / "particles_00002.vtu").string();
  const Result s =
      run("surface " + vtu + " --out " + (dir_ / "m.obj").string() + " --vdb " + (dir_ / "g.vdb").string());
  ASSERT_EQ(s.code, 0) << s.output;
  EXPECT_NE(s.output.find("triangles"), std::string::npos) << s.output;
  EXPECT_GT(fs::file_size(dir_ / "m.obj"), 1000u);
  EXPECT_GT(fs::file_size(dir_ / "g.vdb"), 100u);

  // Bad input: exit 2 and a message naming the problem, nothing written.
  Result bad = run("surface " + (dir_ / "missing.vtu").string() + " --out " + (dir_ / "x.ply").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("missing.vtu"), std::string::npos) << bad.output;
  bad = run("surface " + vtu + " --out " + (dir_ / "x.stl").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find(".ply or .obj"), std::string::npos) << bad.output;
  std::ofstream(dir_ / "broken.vtu")
      << "<VTKFile type=\"UnstructuredGrid\" header_type=\"UInt32\"><Piece NumberOfPoints=\"3\">";
  bad = run("surface " + (dir_ / "broken.vtu").string() + " --out " + (dir_ / "x.ply").string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  // A fluid particle beyond the voxels' reach (or not finite): the message names the snapshot file.
  for (const float far : {1e9f, std::numeric_limits<float>::infinity()}) {
    mpscave::sim::Snapshot snap = mpscave::sim::readVtu(vtu);
    std::size_t fluid = 0;
    while (snap.types.at(fluid) != mpscave::sim::ParticleType::Fluid) ++fluid;
    snap.positions[fluid].x() = far;
    mpscave::sim::writeFileAtomically((dir_ / "far.vtu").string(), mpscave::sim::toVtu(snap));
    bad = run("surface " + (dir_ / "far.vtu").string() + " --out " + (dir_ / "x.ply").string());
    EXPECT_EQ(bad.code, 2) << bad.output;
    EXPECT_NE(bad.output.find("far.vtu: "), std::string::npos) << bad.output;
    EXPECT_NE(bad.output.find("cannot be meshed"), std::string::npos) << bad.output;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.ply"));
}

// `mpscave render`: a PNG from a snapshot's surface and from its particles; no EGL gives exit code 3 and
// a message, not a crash.
TEST_F(SimulateCommand, RenderWritesPngsAndReportsMissingGraphics) {
  const std::string scene = writeScene(kTiny);
  ASSERT_EQ(run("simulate " + scene + " --out " + (dir_ / "out").string() + " --quiet").code, 0);
  const std::string vtu = (dir_ / "out" / "particles_00002.vtu").string();
  Result r = run("render --snapshot " + vtu + " --out " + (dir_ / "water.png").string() + " --size 96x64");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_GT(fs::file_size(dir_ / "water.png"), 1000u);
  r = run("render --snapshot " + vtu + " --particles pressure --out " + (dir_ / "p.png").string() +
          " --size 96x64");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("colour legend: pressure"), std::string::npos) << r.output;
  r = run("render --snapshot " + vtu + " --particles vorticity --out " + (dir_ / "v.png").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no particle field \"vorticity\""), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "v.png"));
  // No EGL vendor library: glvnd finds nothing to load.
  r = run("render --snapshot " + vtu + " --out " + (dir_ / "none.png").string(),
          "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("no usable EGL"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "none.png"));
}

// Every reader of user files reports a bad file as bad input: exit 2, the file named, nothing written.
// Meshes (the PLY reader and assimp's formats), particle snapshots (VTU), caches and tracking logs.
TEST_F(SimulateCommand, BadUserFilesExitWith2NamingTheFile) {
  auto expectBadInput = [&](const std::string& arguments, const std::string& file, const std::string& what) {
    const Result r = run(arguments);
    EXPECT_EQ(r.code, 2) << arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
  };
  // A PLY whose vertices lack y and z.
  const std::string ply = (dir_ / "flat.ply").string();
  std::ofstream(ply) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nelement face 1\n"
                        "property list uchar int vertex_indices\nend_header\n0\n1\n2\n3 0 1 2\n";
  expectBadInput("render --mesh " + ply + " --out " + (dir_ / "m.png").string(), ply,
                 "expected vertex x y z");
  expectBadInput("render --mesh " + (dir_ / "missing.ply").string() + " --out " + (dir_ / "m.png").string(),
                 "missing.ply", "cannot open mesh file");
  // Not a mesh in a format assimp reads (OBJ), as a static scene mesh.
  const std::string obj = (dir_ / "garbage.obj").string();
  std::ofstream(obj) << "this is not a mesh\n";
  const std::string scene = writeScene(kTiny);
  ASSERT_EQ(run("simulate " + scene + " --out " + (dir_ / "out").string() + " --quiet").code, 0);
  const std::string vtu = (dir_ / "out" / "particles_00002.vtu").string();
  expectBadInput("render --snapshot " + vtu + " --static " + obj + " --out " + (dir_ / "s.png").string(), obj,
                 "cannot import mesh");
  EXPECT_FALSE(fs::exists(dir_ / "m.png"));
  EXPECT_FALSE(fs::exists(dir_ / "s.png"));
  // A damaged snapshot, cache and tracking log.
  const std::string badVtu = (dir_ / "bad.vtu").string();
  std::ofstream(badVtu) << "<VTKFile type=\"PolyData\">\n";
  expectBadInput("render --snapshot " + badVtu + " --out " + (dir_ / "b.png").string(), badVtu,
                 "UnstructuredGrid");
  const std::string badCache = (dir_ / "bad.mpscache").string();
  std::ofstream(badCache) << "not a cache";
  expectBadInput("play " + badCache + " --display " + std::string(MPSCAVE_ASSETS) +
                     "/displays/hmd.json --frames 1 --out " + (dir_ / "p").string(),
                 badCache, "particle cache");
  const std::string badLog = (dir_ / "bad_log.csv").string();
  std::ofstream(badLog) << "not a tracking log\n";
  expectBadInput("render --snapshot " + vtu + " --display " + std::string(MPSCAVE_ASSETS) +
                     "/displays/cave4.json --tracking replay:" + badLog + " --out " + (dir_ / "t").string(),
                 badLog, "");
}

// `mpscave render --display`: a snapshot through a CAVE with a scripted head writes every wall's eye
// images, the unfolded CAVE and a summary; a head outside a wall skips that wall with a message; bad
// display files exit 2 naming the file and the wall. `mpscave display` prints the frusta; `mpscave
// tracking` records a source that replay plays back.
TEST_F(SimulateCommand, RenderThroughADisplayWithTracking) {
  const std::string scene = writeScene(kTiny);
  ASSERT_EQ(run("simulate " + scene + " --out " + (dir_ / "out").string() + " --quiet").code, 0);
  const std::string vtu = (dir_ / "out" / "particles_00002.vtu").string();
  const std::string displays = std::string(MPSCAVE_ASSETS) + "/displays/";
  const std::string path = std::string(MPSCAVE_ASSETS) + "/tracking/look_around.json";
  Result r = run("render --snapshot " + vtu + " --display " + displays + "cave4.json --tracking " + path +
                 " --frames 2 --pixel-scale 0.06 --record " + (dir_ / "head.csv").string() + " --out " +
                 (dir_ / "cave").string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name : {"front_left_00000.png", "front_right_00001.png", "floor_left_00001.png",
                           "unfolded_left_00000.png", "unfolded_right_00001.png", "summary.json"})
    EXPECT_TRUE(fs::exists(dir_ / "cave" / name)) << name;
  std::stringstream summary;
  summary << std::ifstream(dir_ / "cave" / "summary.json").rdbuf();
  EXPECT_NE(summary.str().find("\"render_ms_per_view\""), std::string::npos);
  // The recorded head path replays to the same images.
  r = run("render --snapshot " + vtu + " --display " + displays +
          "cave4.json --tracking replay:" + (dir_ / "head.csv").string() +
          " --frames 2 --pixel-scale 0.06 --out " + (dir_ / "replay").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto bytes = [](const fs::path& p) {
    std::stringstream s;
    s << std::ifstream(p, std::ios::binary).rdbuf();
    return s.str();
  };
  EXPECT_TRUE(bytes(dir_ / "cave" / "front_left_00001.png") ==
              bytes(dir_ / "replay" / "front_left_00001.png"))
      << "the replayed head gives other images";

  // A head 5 cm behind the left wall: that wall is skipped (written black), the others drawn.
  r = run("render --snapshot " + vtu + " --display " + displays + "cave4.pvx --tracking fixed:-1.55,1.6,0" +
          " --pixel-scale 0.06 --stereo anaglyph --out " + (dir_ / "behind").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find(
                "wall \"left\", left eye: the eye is 0.082 m behind the wall's plane; the wall is skipped"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "behind" / "front_anaglyph_00000.png"));

  // Bad display file: exit 2, the file and the wall named, nothing drawn.
  std::ofstream(dir_ / "bad.json") << R"({"version": 1, "type": "cave", "walls": [{"name": "front",
      "lower_left": [0, 0, 0], "lower_right": [1, 0, 0], "upper_left": [0.5, 1, 0], "pixels": [64, 64]}]})";
  r = run("render --snapshot " + vtu + " --display " + (dir_ / "bad.json").string() + " --out " +
          (dir_ / "bad").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.json: wall \"front\" (/walls/0): corners do not form a rectangle"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
  r = run("render --snapshot " + vtu + " --display " + displays + "cave4.json --tracking fixed:1,2 --out " +
          (dir_ / "bad").string());
  EXPECT_EQ(r.code, 2) << r.output;

  // Desktop window (Xvfb): the anaglyph window shows the frames; without an X display, exit 3.
  r = run("render --snapshot " + vtu + " --display " + displays +
              "desktop.json --window --frames 3 --pixel-scale 0.1",
          "xvfb-run -a -s '-screen 0 1280x1024x24'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("window \"front\": 1024x1024"), std::string::npos) << r.output;
  r = run("render --snapshot " + vtu + " --display " + displays + "desktop.json --window --frames 1",
          "env -u DISPLAY");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("DISPLAY is unset"), std::string::npos) << r.output;

  r = run("display " + displays + "cave_lab.json --head 0.2,1.6,0.1");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("floor"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1920x1440"), std::string::npos) << r.output;

  r = run("tracking " + path + " --seconds 0.3 --rate 50 --record " + (dir_ / "live.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("head tracked"), std::string::npos) << r.output;
  r = run("tracking replay:" + (dir_ / "live.csv").string() + " --seconds 0.2 --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
}

// `mpscave bake` and `mpscave play`: a baked cache plays through a CAVE frame by frame (with or without
// stored meshes); a truncated cache plays the frames before the cut with a warning; a file that is not a
// cache, or has no whole frame, exits 2.
TEST_F(SimulateCommand, BakeAndPlayACache) {
  const std::string scene = writeScene(kTiny);
  const std::string cache = (dir_ / "tiny.mpscache").string();
  Result r = run("bake " + scene + " --out " + cache + " --meshes");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("3 frames"), std::string::npos) << r.output;
  const std::string cave = std::string(MPSCAVE_ASSETS) + "/displays/cave4.json";
  r = run("play " + cache + " --display " + cave + " --pixel-scale 0.05 --out " + (dir_ / "p").string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name :
       {"front_left_00000.png", "front_right_00002.png", "unfolded_left_00002.png", "summary.json"})
    EXPECT_TRUE(fs::exists(dir_ / "p" / name)) << name;
  EXPECT_FALSE(fs::exists(dir_ / "p" / "front_left_00003.png"));
  std::stringstream summary;
  summary << std::ifstream(dir_ / "p" / "summary.json").rdbuf();
  EXPECT_NE(summary.str().find("\"water_frame\": 2"), std::string::npos);
  // Without meshes the surface is rebuilt from the particles: the same pictures.
  r = run("bake " + scene + " --out " + (dir_ / "bare.mpscache").string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("play " + (dir_ / "bare.mpscache").string() + " --display " + cave + " --pixel-scale 0.05 --out " +
          (dir_ / "q").string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto bytes = [](const fs::path& p) {
    std::stringstream s;
    s << std::ifstream(p, std::ios::binary).rdbuf();
    return s.str();
  };
  EXPECT_TRUE(bytes(dir_ / "p" / "front_left_00002.png") == bytes(dir_ / "q" / "front_left_00002.png"));
  // In a window (Xvfb) at real-time rate, to the cache's end.
  r = run("play " + cache + " --display " + std::string(MPSCAVE_ASSETS) +
              "/displays/desktop.json --window --speed 0.5",
          "xvfb-run -a -s '-screen 0 1280x1024x24'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("frames,"), std::string::npos) << r.output;
  // Truncated: the frames before the cut play, with a warning naming the damage.
  const std::string whole = bytes(cache);
  std::ofstream(dir_ / "cut.mpscache", std::ios::binary) << whole.substr(0, whole.size() - 100);
  r = run("play " + (dir_ / "cut.mpscache").string() + " --display " + cave + " --pixel-scale 0.05 --out " +
          (dir_ / "c").string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("truncated in frame 2"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "c" / "front_left_00001.png"));
  EXPECT_FALSE(fs::exists(dir_ / "c" / "front_left_00002.png"));
  std::ofstream(dir_ / "none.mpscache") << "not a cache";
  r = run("play " + (dir_ / "none.mpscache").string() + " --display " + cave + " --out " +
          (dir_ / "n").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("not an mpscave particle cache"), std::string::npos) << r.output;
  std::ofstream(dir_ / "head.mpscache", std::ios::binary) << whole.substr(0, 2000);
  r = run("play " + (dir_ / "head.mpscache").string() + " --display " + cave + " --out " +
          (dir_ / "h").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no frame before it to play"), std::string::npos) << r.output;
  // The header's metadata (JSON, not covered by a CRC) edited to a wrong type: exit 2 naming the file.
  std::string edited = whole;
  const auto method = edited.find("\"method\":\"smooth\"");
  ASSERT_NE(method, std::string::npos) << "the cache's metadata names the surface method";
  edited.replace(method + 9, 8, "12345678");
  std::ofstream(dir_ / "meta.mpscache", std::ios::binary) << edited;
  r = run("play " + (dir_ / "meta.mpscache").string() + " --display " + cave + " --out " +
          (dir_ / "m").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("meta.mpscache: damaged metadata in its header"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "m"));
}

// `mpscave run`: off-screen the pipeline runs in lock step, so two runs give the same images; live in a
// window (Xvfb) it reports its timings; a failing simulation exits 4.
TEST_F(SimulateCommand, RunThePipelineOffscreenAndLive) {
  const std::string scene = writeScene(kTiny);
  const std::string cave = std::string(MPSCAVE_ASSETS) + "/displays/cave4.json";
  for (const char* out : {"a", "b"}) {
    const Result r = run("run " + scene + " --display " + cave +
                         " --offscreen --fps 40 --pixel-scale 0.05 --out " + (dir_ / out).string() +
                         " --tracking " + std::string(MPSCAVE_ASSETS) + "/tracking/look_around.json");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const auto bytes = [](const fs::path& p) {
    std::stringstream s;
    s << std::ifstream(p, std::ios::binary).rdbuf();
    return s.str();
  };
  for (const char* name : {"front_left_00000.png", "floor_right_00002.png", "unfolded_left_00002.png"}) {
    ASSERT_TRUE(fs::exists(dir_ / "a" / name)) << name;
    EXPECT_TRUE(bytes(dir_ / "a" / name) == bytes(dir_ / "b" / name)) << name << " differs between two runs";
  }
  EXPECT_FALSE(fs::exists(dir_ / "a" / "front_left_00003.png"));  // t = 0, 0.025, 0.05: the scene's end
  const std::string summary = bytes(dir_ / "a" / "summary.json");
  EXPECT_NE(summary.find("\"mode\": \"lock-step\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"skipped_snapshots\": 0"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"pose_to_frame_ms\""), std::string::npos);

  Result r = run("run " + scene + " --display " + std::string(MPSCAVE_ASSETS) +
                     "/displays/desktop.json --pixel-scale 0.1",
                 "xvfb-run -a -s '-screen 0 1280x1024x24'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\"mode\":\"live\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("simulated_s_per_wall_s"), std::string::npos) << r.output;

  std::string failing = kTiny;
  failing.replace(failing.find("\"end\": 0.05"), 11, "\"end\": 2, \"step\": \"fixed\", \"dt\": 0.05");
  r = run("run " + writeScene(failing) + " --display " + cave + " --offscreen --pixel-scale 0.05 --out " +
          (dir_ / "f").string());
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("simulation failed at step"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "f" / "front_left_00000.png"));  // the frames before stay
}

// Live, the simulation steps at its own step and shows the first state at or after each frame time,
// instead of cutting each frame's last step short to land on it (lock step does, for frames at exactly
// k / fps): a fixed 5 ms step for 0.2 s at 30 frames per second is 40 steps live, 42 (7 a frame) in lock
// step.
TEST_F(SimulateCommand, LiveStepsAreNotCutToTheFrameTimes) {
  std::string text = kTiny;
  text.replace(text.find("\"end\": 0.05"), 11, "\"end\": 0.2, \"step\": \"fixed\", \"dt\": 0.005");
  const std::string scene = writeScene(text);
  Result r = run("run " + scene + " --display " + std::string(MPSCAVE_ASSETS) +
                     "/displays/desktop.json --pixel-scale 0.1 --fps 30",
                 "xvfb-run -a -s '-screen 0 1280x1024x24'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(jsonCount(r.output, "steps"), 40) << r.output;
  r = run("run " + scene + " --display " + std::string(MPSCAVE_ASSETS) +
          "/displays/cave4.json --offscreen --fps 30 --pixel-scale 0.02 --out " + (dir_ / "l").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string summary = readText(dir_ / "l" / "summary.json");
  EXPECT_EQ(jsonCount(summary, "steps"), 42) << summary;
}

TEST_F(SimulateCommand, RunCommandLineErrorsExitWith2) {
  const std::string scene = std::string(MPSCAVE_ASSETS) + "/scenes/dam_break_2d.json";
  const std::string cave = std::string(MPSCAVE_ASSETS) + "/displays/cave4.json";
  const std::string out = " --offscreen --out " + (dir_ / "o").string();
  struct Case {
    std::string arguments, message;
  };
  for (const Case& c :
       {Case{"run " + (dir_ / "missing.json").string() + " --display " + cave + out,
             "cannot open scene file"},
        Case{"run " + scene + " --display " + (dir_ / "cave9.json").string() + out,
             "cannot open the display file"},
        Case{"run " + scene + " --display " + cave + " --frames -3" + out, "--frames: Value -3 not in range"},
        Case{"run " + scene + " --display " + cave + " --frames abc" + out, "--frames: Value abc"},
        Case{"run " + scene + " --display " + cave + " --threads 0" + out,
             "--threads: must be greater than 0, got 0"},
        Case{"run " + scene + " --display " + cave + " --offscreen", "--offscreen needs --out"}}) {
    const Result r = run(c.arguments);
    EXPECT_EQ(r.code, 2) << c.arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.arguments << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(dir_ / "o" / "summary.json"));
}

TEST_F(SimulateCommand, EveryShippedSceneRunsAFewFramesOffscreen) {
  const std::string cave = std::string(MPSCAVE_ASSETS) + "/displays/cave4.json";
  int scenes = 0;
  for (const auto& e : fs::directory_iterator(std::string(MPSCAVE_ASSETS) + "/scenes")) {
    if (e.path().extension() != ".json") continue;
    ++scenes;
    const fs::path out = dir_ / e.path().stem();
    // Three frames 0.01 s apart: the meshes, inflows and walls of each scene set up and step.
    const Result r =
        run("run " + e.path().string() + " --display " + cave +
            " --offscreen --frames 3 --fps 100 --pixel-scale 0.04 --threads 2 --out " + out.string());
    ASSERT_EQ(r.code, 0) << e.path() << "\n" << r.output;
    EXPECT_TRUE(fs::exists(out / "unfolded_left_00002.png")) << e.path();
    EXPECT_TRUE(fs::exists(out / "summary.json")) << e.path();
  }
  EXPECT_GE(scenes, 5);
}

#ifdef MPSCAVE_STUDY
// bench/mpscave_study: a quick study of one case writes one CSV row per planned run; started again after
// an interruption (rows lost), it runs only what is missing.
TEST_F(SimulateCommand, StudyResumesWithoutRedoingFinishedRuns) {
  const std::string study =
      std::string(MPSCAVE_STUDY) + " --quick --only still_2d --jobs 2 --out " + (dir_ / "s").string();
  auto run2 = [](const std::string& command) {
    Result r;
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    std::array<char, 4096> buffer{};
    while (std::fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
    const int status = pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
  };
  Result r = run2(study);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = [&] {
    std::ifstream in(dir_ / "s" / "runs.csv");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  };
  const auto all = rows();
  ASSERT_GT(all.size(), 10u);
  EXPECT_NE(r.output.find("0 already in"), std::string::npos) << r.output;
  // Interrupted: the last five rows never made it.
  {
    std::ofstream out(dir_ / "s" / "runs.csv");
    for (std::size_t i = 0; i + 5 < all.size(); ++i) out << all[i] << '\n';
  }
  r = run2(study);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(all.size() - 6) + " already in"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("5 to run"), std::string::npos) << r.output;
  EXPECT_EQ(rows().size(), all.size());
  // Failures are named: the 8 ms step fails in the still tank.
  std::stringstream csv;
  csv << std::ifstream(dir_ / "s" / "runs.csv").rdbuf();
  EXPECT_NE(csv.str().find(",failed,penetration,"), std::string::npos);
}
#endif  // MPSCAVE_STUDY

// SIGINT and SIGTERM end a long command as Escape does (app/Interrupt.hpp): `simulate` stops after a step,
// its VTU files are whole and summary.json says "interrupted", exit 130; `bake` keeps a sound cache of
// the frames it wrote, exit 143. (Before: the default action, no summary, exit by the signal.)
TEST_F(SimulateCommand, SigintAndSigtermEndLongCommandsWithTheirOutputsWhole) {
  const std::string scene = std::string(MPSCAVE_ASSETS) + "/scenes/flood_room.json";
  const fs::path out = dir_ / "sim";
  Result r = mpscave::test::runInterrupted("simulate " + scene + " --out " + out.string() + " --threads 1",
                                           out / "particles_00005.vtu", "INT", dir_);
  EXPECT_EQ(r.code, 130) << r.output;
  EXPECT_NE(r.output.find("interrupted by SIGINT at t = "), std::string::npos) << r.output;
  const std::string summary = readText(out / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"interrupted\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"signal\": \"SIGINT\""), std::string::npos) << summary;
  const long outputs = jsonCount(summary, "outputs");
  EXPECT_GE(outputs, 6);
  EXPECT_LT(outputs, 170) << "ran to the scene's end";  // 17 s at 0.1 s
  long vtus = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
    if (e.path().extension() != ".vtu") continue;
    ++vtus;
    EXPECT_GT(mpscave::sim::readVtu(e.path().string()).size(), 0u) << name;
  }
  EXPECT_EQ(vtus, outputs);

  const fs::path cache = dir_ / "flood.mpscache";
  r = mpscave::test::runInterrupted("bake " + scene + " --out " + cache.string() + " --threads 1", cache,
                                    "TERM", dir_);
  EXPECT_EQ(r.code, 143) << r.output;
  EXPECT_NE(r.output.find("interrupted by SIGTERM"), std::string::npos) << r.output;
  const mpscave::sim::ParticleCacheReader reader(cache.string());
  EXPECT_EQ(reader.problem(), "");
  EXPECT_GE(reader.frames(), 1u);
  EXPECT_LT(reader.time(reader.frames() - 1), 16.9);
}

// The demo's flood (scripts/demo bakes flood_room to its end and plays every frame): by the last frame,
// 17 s, the room's water stands at knee height, at least 0.4 m deep on average over its 5 x 4 m floor
// (measured: 0.48 m, 9,518 particles of l0^3 = 1 litre in the room). The demo used to stop at 4 s: 3,061
// particles, a stream 0.15 m deep on average.
TEST_F(SimulateCommand, TheDemosFloodEndsKneeDeepInTheRoom) {
  const fs::path cache = dir_ / "flood.mpscache";
  const Result r = run("bake " + std::string(MPSCAVE_ASSETS) + "/scenes/flood_room.json --out " +
                       cache.string() + " --threads 2 --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const mpscave::sim::ParticleCacheReader reader(cache.string());
  ASSERT_EQ(reader.problem(), "");
  ASSERT_GE(reader.frames(), 2u);
  const std::size_t last = reader.frames() - 1;
  EXPECT_NEAR(reader.time(last), 17.0, 1e-6);
  const mpscave::sim::Snapshot s = reader.read(last).snapshot;
  std::size_t inRoom = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& x = s.positions[i];
    if (s.types[i] == mpscave::sim::ParticleType::Fluid && x.x() > 0 && x.x() < 5 && x.y() > 0 && x.y() < 4)
      ++inRoom;
  }
  const double depth = static_cast<double>(inRoom) * std::pow(s.l0, 3) / 20.0;
  std::printf("flood_room at %.1f s: %zu fluid particles in the room, %.2f m deep on average\n",
              reader.time(last), inRoom, depth);
  EXPECT_GE(depth, 0.4);
}

// `mpscave --version` names the version, the commit and the build type; `mpscave doctor` says what works
// here: it exits 0 and names llvmpipe as the renderer on this machine (no GPU), and with EGL hidden (no
// glvnd vendor library) it says off-screen rendering does not work and exits 3.
TEST_F(SimulateCommand, VersionAndDoctorSayWhatThisMachineCanRun) {
  Result r = run("--version");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("mpscave 0.1.0 (commit "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" build)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("OpenXR: "), std::string::npos) << r.output;
  r = run("doctor", "env -u DISPLAY");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("EGL        ok"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("llvmpipe"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("windows    no"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("DTrack"), std::string::npos) << r.output;
  r = run("doctor", "env -u DISPLAY __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("EGL        no"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no usable graphics"), std::string::npos) << r.output;
}

// `run --loop` (issue 42, one item): at the scene's end it starts again from t = 0 with the display kept.
// Off-screen, frame k shows the scene's frame k modulo its frames: the tiny scene's 3 frames (t = 0, 0.025,
// 0.05) over 7 frames are 3 loops, whose first frames are byte for byte the first loop's, with 2 restarts
// reported. Off-screen without --frames it would never end: refused (exit 2).
TEST_F(SimulateCommand, RunLoopsTheSceneFromItsStart) {
  const std::string scene = writeScene(kTiny);
  const std::string cave = std::string(MPSCAVE_ASSETS) + "/displays/cave4.json";
  const fs::path out = dir_ / "loop";
  Result r = run("run " + scene + " --display " + cave +
                 " --offscreen --loop --frames 7 --fps 40 --pixel-scale 0.05 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto bytes = [](const fs::path& p) {
    std::stringstream s;
    s << std::ifstream(p, std::ios::binary).rdbuf();
    return s.str();
  };
  ASSERT_TRUE(fs::exists(out / "front_left_00006.png"));
  EXPECT_FALSE(fs::exists(out / "front_left_00007.png"));
  const std::string first = bytes(out / "front_left_00000.png");
  EXPECT_TRUE(first == bytes(out / "front_left_00003.png")) << "the second loop's first frame differs";
  EXPECT_TRUE(first == bytes(out / "front_left_00006.png")) << "the third loop's first frame differs";
  EXPECT_FALSE(first == bytes(out / "front_left_00002.png")) << "the water did not move";
  EXPECT_EQ(jsonCount(readText(out / "summary.json"), "restarts"), 2) << r.output;
  r = run("run " + scene + " --display " + cave + " --offscreen --loop --out " + (dir_ / "never").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--loop off-screen needs --frames"), std::string::npos) << r.output;
}
