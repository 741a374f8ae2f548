// Scene files: shipped scenes load; each kind of bad input names the file, the JSON pointer and what
// was expected; the documentation is the parameter table the parser uses.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Errors.hpp"

using namespace mpscave::sim;

namespace {

const char* kValid = R"({
  "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
  "time": {"end": 0.1},
  "tank": {"min": [0, 0], "max": [0.2, 0.2]},
  "fluid": [{"min": [0, 0], "max": [0.1, 0.1]}]
})";

/// The scene text with `from` replaced by `to` (the edit must apply).
std::string edited(const std::string& from, const std::string& to) {
  std::string s = kValid;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

/// Parses and returns the InputError's pointer and message.
std::pair<std::string, std::string> errorOf(const std::string& text) {
  try {
    parseScene(text, "bad.json");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.json");
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
    return {e.pointer(), e.what()};
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return {};
}

}  // namespace

TEST(Scene, ShippedScenesLoad) {
  for (const char* name : {"hydrostatic_2d.json", "dam_break_2d.json", "dam_break_3d.json"}) {
    const Scene s = test::shippedScene(name);
    EXPECT_FALSE(s.description.empty()) << name;
    EXPECT_TRUE(s.tank.has_value()) << name;
    EXPECT_EQ(s.source, PressureSource::Derived) << name;
  }
}

TEST(Scene, DefaultsComeFromTheTable) {
  const Scene s = parseScene(kValid, "ok.json");
  EXPECT_EQ(s.dimension, 2);
  EXPECT_DOUBLE_EQ(s.rho0, 1000.0);
  EXPECT_DOUBLE_EQ(s.gravity[1], -9.81);
  EXPECT_EQ(s.source, PressureSource::Derived);
  EXPECT_EQ(s.densityEstimate, DensityEstimate::NumberDensity);
  EXPECT_EQ(s.solver, SolverKind::DeflatedCg);
  EXPECT_EQ(s.stepMode, TimeStepMode::Adaptive);
  ASSERT_TRUE(s.tank.has_value());
  ASSERT_EQ(s.tank->open.size(), 1u);
  EXPECT_EQ(s.tank->open[0], Side::Top);
}

TEST(Scene, UnknownKey) {
  const auto [pointer, message] = errorOf(edited("\"end\": 0.1", "\"end\": 0.1, \"ends\": 2"));
  EXPECT_EQ(pointer, "/time/ends");
  EXPECT_NE(message.find("unknown key"), std::string::npos);
  EXPECT_NE(message.find("output_interval"), std::string::npos);  // lists what is allowed
}

TEST(Scene, WrongType) {
  const auto [pointer, message] = errorOf(edited("\"l0\": 0.01", "\"l0\": \"small\""));
  EXPECT_EQ(pointer, "/l0");
  EXPECT_NE(message.find("expected a number"), std::string::npos);
}

TEST(Scene, UnknownWord) {
  const auto [pointer, message] =
      errorOf(edited("\"time\"", "\"pressure\": {\"source\": \"magic\"}, \"time\""));
  EXPECT_EQ(pointer, "/pressure/source");
  EXPECT_NE(message.find("\"derived\""), std::string::npos);
}

TEST(Scene, OutOfRange) {
  const auto [pointer, message] = errorOf(edited("\"l0\": 0.01", "\"l0\": -0.01"));
  EXPECT_EQ(pointer, "/l0");
  EXPECT_NE(message.find("out of range"), std::string::npos);
  EXPECT_EQ(errorOf(edited("\"dimension\": 2", "\"dimension\": 4")).first, "/dimension");
  EXPECT_EQ(errorOf(edited("\"version\": 1", "\"version\": 7")).first, "/version");
  // A seed is a candidate: seed_beta above beta is refused, equal to it is the one-threshold test.
  const auto [seedPointer, seedMessage] =
      errorOf(edited("\"time\"", "\"surface\": {\"beta\": 0.9, \"seed_beta\": 0.95}, \"time\""));
  EXPECT_EQ(seedPointer, "/surface/seed_beta");
  EXPECT_NE(seedMessage.find("<= beta (0.9)"), std::string::npos) << seedMessage;
  EXPECT_DOUBLE_EQ(parseScene(edited("\"time\"", "\"surface\": {\"seed_beta\": 0.97}, \"time\""), "ok.json")
                       .surfaceSeedBeta,
                   0.97);
}

TEST(Scene, VectorOfWrongLength) {
  const auto [pointer, message] = errorOf(edited("\"max\": [0.1, 0.1]", "\"max\": [0.1, 0.1, 0.1]"));
  EXPECT_EQ(pointer, "/fluid/0/max");
  EXPECT_NE(message.find("array of 2 numbers"), std::string::npos);
}

TEST(Scene, MissingRequired) {
  const auto [pointer, message] = errorOf(edited("\"l0\": 0.01,", ""));
  EXPECT_EQ(pointer, "/l0");
  EXPECT_NE(message.find("missing"), std::string::npos);
}

TEST(Scene, FluidOutsideTheTank) {
  const auto [pointer, message] = errorOf(edited("\"max\": [0.1, 0.1]", "\"max\": [0.3, 0.1]"));
  EXPECT_EQ(pointer, "/fluid/0");
  EXPECT_NE(message.find("outside the tank"), std::string::npos);
}

TEST(Scene, FluidOverlappingAWall) {
  const auto [pointer, message] =
      errorOf(edited("\"fluid\"", "\"obstacles\": [{\"min\": [0.05, 0], \"max\": [0.08, 0.05]}], \"fluid\""));
  EXPECT_EQ(pointer, "/fluid/0");
  EXPECT_NE(message.find("overlaps the solid box /obstacles/0"), std::string::npos);
}

// Distance walls need no solid layers, but a solid box thinner than their reach (the largest radius less
// l0: 2.1 l0 at the default radii) is refused by name.
TEST(Scene, DistanceWallsRefuseABoxThinnerThanTheirReach) {
  const std::string distance = edited("\"time\"", "\"walls\": \"distance\", \"time\"");
  auto withObstacle = [&](const std::string& box) {
    std::string s = distance;
    return s.insert(s.find("\"fluid\""), "\"obstacles\": [" + box + "], ");
  };
  const auto [pointer, message] = errorOf(withObstacle(R"({"min": [0.15, 0], "max": [0.17, 0.1]})"));
  EXPECT_EQ(pointer, "/obstacles/0");
  EXPECT_NE(message.find("thinner than the distance walls' reach (0.021 m"), std::string::npos) << message;
  const Scene thick = parseScene(withObstacle(R"({"min": [0.15, 0], "max": [0.18, 0.1]})"), "ok.json");
  EXPECT_EQ(thick.walls, WallModel::Distance);
  EXPECT_EQ(thick.obstacles.size(), 1u);
  // With particle walls the same thin box loads (its own layers decide).
  EXPECT_NO_THROW(parseScene(
      edited("\"fluid\"", "\"obstacles\": [{\"min\": [0.15, 0], \"max\": [0.17, 0.1]}], \"fluid\""),
      "ok.json"));
}

// Solid layers: solved walls need the Laplacian radius (3.1 l0 by default), mirrored walls only
// re_gradient - 1 (1.1 l0), so two layers serve them and one does not.
TEST(Scene, SolidLayersFollowTheWallModel) {
  const std::string twoLayers = "\"wall_layers\": 1, \"dummy_layers\": 1";
  const std::string oneLayer = "\"wall_layers\": 1, \"dummy_layers\": 0";
  const auto tank = [&](const std::string& layers, const std::string& walls) {
    std::string s = edited("\"max\": [0.2, 0.2]}", "\"max\": [0.2, 0.2], " + layers + "}");
    const auto at = s.find("\"time\"");
    return s.insert(at, "\"pressure\": {\"walls\": \"" + walls + "\"}, ");
  };
  const auto [pointer, message] = errorOf(tank(twoLayers, "solved"));
  EXPECT_EQ(pointer, "/tank/dummy_layers");
  EXPECT_NE(message.find("the Laplacian radius (3.1 l0)"), std::string::npos) << message;
  const Scene mirrored = parseScene(tank(twoLayers, "mirrored"), "ok.json");
  EXPECT_EQ(mirrored.wallPressure, WallPressure::Mirrored);
  EXPECT_EQ(parseScene(kValid, "ok.json").wallPressure, WallPressure::Solved);
  const auto [onePointer, oneMessage] = errorOf(tank(oneLayer, "mirrored"));
  EXPECT_EQ(onePointer, "/tank/dummy_layers");
  EXPECT_NE(oneMessage.find("re_gradient - 1 l0 (1.1 l0)"), std::string::npos) << oneMessage;
  EXPECT_EQ(errorOf(tank(twoLayers, "ghost")).first, "/pressure/walls");
}

TEST(Scene, NotJsonAndMissingFile) {
  EXPECT_EQ(errorOf("{ not json").first, "");
  // A number beyond double's range is a JSON error too (it escaped as exit code 1 without the file's name).
  const auto [pointer, message] = errorOf(edited("\"l0\": 0.01", "\"l0\": 1e999"));
  EXPECT_EQ(pointer, "");
  EXPECT_NE(message.find("not valid JSON"), std::string::npos) << message;
  try {
    loadScene("/nonexistent/scene.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  try {
    loadScene(MPSCAVE_ASSETS);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a folder, not a scene file"), std::string::npos) << e.what();
  }
}

TEST(Scene, DocumentationIsTheParameterTable) {
  // docs/scene-format.md embeds the table between markers; regenerate with `mpscave scene-params`.
  std::ifstream in(std::string(MPSCAVE_ASSETS) + "/../docs/scene-format.md");
  ASSERT_TRUE(in) << "docs/scene-format.md is missing";
  std::stringstream doc;
  doc << in.rdbuf();
  EXPECT_NE(doc.str().find(sceneParameterTable()), std::string::npos)
      << "docs/scene-format.md is out of date: run scripts/update-docs";
}

TEST(Scene, WaterSurfaceSection) {
  Scene s = parseScene(kValid, "ok.json");
  EXPECT_EQ(s.waterSurface.method, "smooth");
  EXPECT_FALSE(s.waterSurface.voxelSize.has_value());  // the method's measured default
  s = parseScene(edited("\"time\"",
                        "\"water_surface\": {\"method\": \"spheres\", \"voxel_size\": 0.4, "
                        "\"smoothing_passes\": 3, \"slab_thickness\": 0.05}, \"time\""),
                 "ok.json");
  EXPECT_EQ(s.waterSurface.method, "spheres");
  EXPECT_DOUBLE_EQ(*s.waterSurface.voxelSize, 0.4);
  EXPECT_EQ(s.waterSurface.smoothingPasses, 3);
  EXPECT_DOUBLE_EQ(s.waterSurface.slabThickness, 0.05);
  EXPECT_EQ(errorOf(edited("\"time\"", "\"water_surface\": {\"method\": \"blobs\"}, \"time\"")).first,
            "/water_surface/method");
  EXPECT_EQ(errorOf(edited("\"time\"", "\"water_surface\": {\"voxel_size\": 0}, \"time\"")).first,
            "/water_surface/voxel_size");
  EXPECT_EQ(errorOf(edited("\"time\"", "\"water_surface\": {\"rasteriser\": \"openvdb\"}, \"time\"")).first,
            "/water_surface/rasteriser");  // 3D only
}
