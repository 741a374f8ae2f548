// Scene meshes as solids (app/SceneGeometry: assimp import, OpenVDB level set, wall particles), tested on
// the shipped flood_room; bad meshes named with their JSON pointer; and a rendered frame of dam_break_3d
// through cave4 against its golden image (the whole binary: scene, simulation, surface, CAVE views).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>

#include "RunBinary.hpp"
#include "SceneGeometry.hpp"
#include "mpscave/render/Image.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Scene.hpp"

namespace fs = std::filesystem;
using namespace mpscave;

namespace {

std::string asset(const std::string& relative) { return std::string(MPSCAVE_ASSETS) + "/" + relative; }

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("mpscave_scene_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// Runs `scene` to `until` (s), checking every 0.1 s that no fluid centre is inside one of the scene's
/// meshes; returns the fluid count at the end.
std::size_t expectNoFluidInsideTheMeshes(const sim::Scene& scene, const app::SceneGeometry& g, double until) {
  auto sim = app::createSimulation(scene, g);
  std::size_t fluid = 0;
  while (sim->time() < until - 1e-9) {
    const double next = std::min(until, sim->time() + 0.1);
    while (sim->time() < next - 1e-9) sim->step(next - sim->time());
    const sim::Snapshot s = sim->snapshot();
    fluid = sim->particleCount(sim::ParticleType::Fluid);
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.types[i] != sim::ParticleType::Fluid) continue;
      const Eigen::Vector3d p = s.positions[i].cast<double>();
      for (const auto& solid : g.solids) {
        bool inBounds = true;
        for (int a = 0; a < 3; ++a)
          inBounds = inBounds && p[a] >= solid.bounds.min[a] && p[a] <= solid.bounds.max[a];
        if (!inBounds) continue;
        const double distance = solid.distance(p);
        EXPECT_GT(distance, 0.0) << "fluid inside " << solid.name << " at " << p.transpose() << ", t = " << sim->time();
        if (!(distance > 0.0)) return fluid;
      }
    }
  }
  return fluid;
}

}  // namespace

TEST(SceneGeometry, FloodRoomFurnitureKeepsTheWaterOut) {
  const sim::Scene scene = sim::loadScene(asset("scenes/flood_room.json"));
  const app::SceneGeometry g = app::loadSceneGeometry(scene);
  ASSERT_EQ(g.solids.size(), scene.meshes.size());
  ASSERT_EQ(g.statics.size(), scene.meshes.size());
  // The level set is a signed distance: a table leg's centre is inside, the room's middle is outside.
  auto distance = [&](const std::string& name, const Eigen::Vector3d& p) {
    for (const auto& s : g.solids)
      if (s.name == name) return s.distance(p);
    ADD_FAILURE() << "no solid " << name;
    return 0.0;
  };
  EXPECT_LT(distance("table", {3.05, 2.45, 0.3}), 0.0);
  EXPECT_NEAR(distance("table", {3.05, 2.45 - 0.2, 0.3}), 0.15, 0.02);  // 0.15 m in front of a leg
  EXPECT_NEAR(distance("floor", {2.0, 2.0, 0.1}), 0.1, 0.01);
  EXPECT_LT(distance("walls", {5.1, 2.0, 0.5}), 0.0);

  {
    auto sim = app::createSimulation(scene, g);
    EXPECT_GT(sim->particleCount(sim::ParticleType::Wall), 5000u);
    EXPECT_GT(sim->particleCount(sim::ParticleType::Dummy), 1000u);
  }
  // By 1.2 s the water has crossed the room past the chairs and table legs: no fluid centre is inside a mesh.
  EXPECT_GT(expectNoFluidInsideTheMeshes(scene, g, 1.2), 700u);  // the inflow ran: 800 particles a second
}

// tsunami_street with distance walls (sim/src/DistanceWalls.hpp): no solid particle, and the meshes'
// sampled distance keeps the water out of its buildings and car through the bore's arrival, as their
// particles do. flood_room's furniture is thinner than the distance walls' reach at its l0 (a 5 cm table
// top and 8 cm chair legs and door frame at l0 = 0.1 m, where water on both sides of a part closer than
// 0.11 m sees itself through it): distance walls refuse it, naming a thin part.
TEST(SceneGeometry, DistanceWallsKeepTheWaterOutOfTheRoomScenesMeshes) {
  {
    sim::Scene scene = sim::loadScene(asset("scenes/tsunami_street.json"));
    scene.walls = sim::WallModel::Distance;
    const app::SceneGeometry g = app::loadSceneGeometry(scene);
    {
      auto sim = app::createSimulation(scene, g);
      EXPECT_EQ(sim->particleCount(sim::ParticleType::Wall) + sim->particleCount(sim::ParticleType::Dummy),
                0u);
    }
    EXPECT_GT(expectNoFluidInsideTheMeshes(scene, g, 1.5), 3000u);
  }
  sim::Scene room = sim::loadScene(asset("scenes/flood_room.json"));
  room.walls = sim::WallModel::Distance;
  try {
    app::loadSceneGeometry(room);
    ADD_FAILURE() << "flood_room's thin furniture was taken for distance walls";
  } catch (const sim::InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("thinner than the distance walls' reach (0.11 m"), std::string::npos) << message;
    EXPECT_EQ(e.pointer().rfind("/meshes/", 0), 0u) << message;
  }
}

// Distance walls refuse a mesh with a part thinner than their reach, as they refuse such a box: a 3 cm
// plate at l0 = 0.05 m (reach 0.055 m), naming the file, its thickness and where; a 6 cm plate and a cube
// pass, and particle walls take the thin plate.
TEST(SceneGeometry, DistanceWallsRefuseAMeshThinnerThanTheirReach) {
  const fs::path dir = scratch("thin_meshes");
  auto plate = [&](const std::string& name, double thickness) {
    // A box 0.6 x 0.6 m across and `thickness` high, wound outward, at z from 0.2 m.
    std::ofstream f(dir / name);
    const double z0 = 0.2, z1 = 0.2 + thickness;
    for (const double z : {z0, z1})
      f << "v 0 0 " << z << "\nv 0.6 0 " << z << "\nv 0.6 0.6 " << z << "\nv 0 0.6 " << z << "\n";
    f << "f 1 3 2\nf 1 4 3\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n"
         "f 5 6 7\nf 5 7 8\n";
  };
  plate("thin.obj", 0.03);
  plate("thick.obj", 0.06);
  plate("cube.obj", 0.6);
  auto load = [&](const std::string& file, sim::WallModel walls) {
    const fs::path path = dir / "scene.json";
    std::ofstream(path) << R"({"format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.05,
      "time": {"end": 0.1}, "kernel": {"re_gradient": 2.1, "re_laplacian": 2.1},
      "fluid": [{"min": [0, 0, 0.9], "max": [0.2, 0.2, 1.1]}], "meshes": [{"file": ")"
                        << file << R"("}], "domain": {"min": [-1, -1, -1], "max": [1, 1, 1.5]}})";
    sim::Scene scene = sim::loadScene(path.string());
    scene.walls = walls;
    std::string message = "(no error)";
    try {
      app::loadSceneGeometry(scene);
    } catch (const sim::InputError& e) {
      message = e.what();
      EXPECT_EQ(e.pointer(), "/meshes/0/file");
    }
    return message;
  };
  const std::string thin = load("thin.obj", sim::WallModel::Distance);
  EXPECT_NE(thin.find("thin.obj is 0.03"), std::string::npos) << thin;
  EXPECT_NE(thin.find("thinner than the distance walls' reach (0.055 m"), std::string::npos) << thin;
  EXPECT_EQ(load("thick.obj", sim::WallModel::Distance), "(no error)");
  EXPECT_EQ(load("cube.obj", sim::WallModel::Distance), "(no error)");
  EXPECT_EQ(load("thin.obj", sim::WallModel::Particles), "(no error)");
}

// The room scenes step at Courant 0.5 (the method's default is 0.2): the same water in 2.5x fewer steps.
// Run to T at the scene's Courant number and at 0.2: the fluid particle count (inflow in, outflows out)
// within 2 %, the kinetic energy within 10 %, the water's mean position within half a particle spacing.
// It guards the choice against a gross failure, not a sharp limit. flood_room runs to 4.5 s: without
// the collision model's check for pairs that pass each other within a step, it blew up at 3.96 s at
// Courant 0.5 (and at 3.3 s at 0.4), two particles ending a step a third of l0 apart.
TEST(SceneGeometry, RoomScenesAtTheirCourantNumberHoldTheWaterOfTheDefaultStep) {
  for (const auto& [name, until] :
       {std::pair<std::string, double>{"flood_room", 4.5}, {"tsunami_street", 1.5}}) {
    sim::Scene scene = sim::loadScene(asset("scenes/" + name + ".json"));
    const app::SceneGeometry g = app::loadSceneGeometry(scene);
    EXPECT_GT(scene.courant, 0.2) << name;
    struct Water {
      std::size_t fluid = 0;
      double kineticEnergy = 0.0;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      long steps = 0;
    };
    auto run = [&](double courant) {
      scene.courant = courant;
      auto sim = app::createSimulation(scene, g);
      Water w;
      while (sim->time() < until - 1e-9) {
        sim->step(until - sim->time());
        ++w.steps;
      }
      const sim::Snapshot s = sim->snapshot();
      for (std::size_t i = 0; i < s.size(); ++i)
        if (s.types[i] == sim::ParticleType::Fluid) w.mean += s.positions[i].cast<double>();
      w.fluid = sim->particleCount(sim::ParticleType::Fluid);
      w.mean /= static_cast<double>(w.fluid);
      w.kineticEnergy = sim->diagnostics().kineticEnergy;
      return w;
    };
    const double own = scene.courant;
    const Water a = run(own), b = run(0.2);
    std::printf("%s at %.1f s, Courant %.2f / 0.2: %ld / %ld steps, %zu / %zu fluid, %.0f / %.0f J\n",
                name.c_str(), until, own, a.steps, b.steps, a.fluid, b.fluid, a.kineticEnergy,
                b.kineticEnergy);
    EXPECT_NEAR(static_cast<double>(a.fluid) / static_cast<double>(b.fluid), 1.0, 0.02) << name;
    EXPECT_NEAR(a.kineticEnergy / b.kineticEnergy, 1.0, 0.1) << name;
    EXPECT_LT((a.mean - b.mean).norm(), 0.5 * scene.l0)
        << name << ": " << a.mean.transpose() << " / " << b.mean.transpose();
    EXPECT_LT(a.steps, b.steps) << name;
  }
}

TEST(SceneGeometry, BadMeshesAreNamedByTheirPointer) {
  const fs::path dir = scratch("bad_meshes");
  std::ofstream(dir / "open.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(dir / "garbage.obj") << "this is not a mesh\n";
  // A unit cube wound outward (from outside, counter-clockwise), then with its top missing, then inside out.
  const std::string cubeVertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
  const std::string sides =
      "f 1 3 2\nf 1 4 3\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  std::ofstream(dir / "cube.obj") << cubeVertices << sides << "f 5 6 7\nf 5 7 8\n";
  std::ofstream(dir / "holed.obj") << cubeVertices << sides;
  std::string inward;
  for (std::istringstream lines(sides + "f 5 6 7\nf 5 7 8\n"); lines;) {
    std::string f;
    int a = 0, b = 0, c = 0;
    if (lines >> f >> a >> b >> c)
      inward += "f " + std::to_string(a) + " " + std::to_string(c) + " " + std::to_string(b) + "\n";
  }
  std::ofstream(dir / "inward.obj") << cubeVertices << inward;
  auto sceneWith = [&](const std::string& file) {
    const fs::path path = dir / "scene.json";
    std::ofstream(path) << R"({"format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.05,
      "time": {"end": 0.1}, "kernel": {"re_laplacian": 2.1}, "fluid": [{"min": [0, 0, 0.5], "max": [0.2, 0.2, 0.7]}],
      "meshes": [{"file": ")" << file << R"("}],
      "domain": {"min": [-1, -1, -1], "max": [1, 1, 1]}})";
    return path.string();
  };
  auto pointerOf = [&](const std::string& file, std::string& message) {
    try {
      app::loadSceneGeometry(sim::loadScene(sceneWith(file)));
    } catch (const sim::InputError& e) {
      message = e.what();
      return e.pointer();
    }
    return std::string("(no error)");
  };
  std::string message;
  EXPECT_EQ(pointerOf("missing.obj", message), "/meshes/0/file");
  EXPECT_NE(message.find("cannot open mesh file"), std::string::npos) << message;
  EXPECT_EQ(pointerOf("open.obj", message), "/meshes/0/file");
  EXPECT_NE(message.find("is not closed: 3 of its edges"), std::string::npos) << message;
  // A cube missing its top: its four top edges border one triangle each; one is named by its midpoint.
  EXPECT_EQ(pointerOf("holed.obj", message), "/meshes/0/file");
  EXPECT_NE(message.find("is not closed: 4 of its edges"), std::string::npos) << message;
  EXPECT_NE(message.find(", 1 m in the scene"), std::string::npos) << message;
  EXPECT_EQ(pointerOf("inward.obj", message), "/meshes/0/file");
  EXPECT_NE(message.find("encloses no volume"), std::string::npos) << message;
  EXPECT_EQ(pointerOf("cube.obj", message), "(no error)") << message;
  // The scene's fluid box lies inside that cube: no water would be left.
  for (const sim::WallModel walls : {sim::WallModel::Particles, sim::WallModel::Distance}) {
    sim::Scene scene = sim::loadScene(sceneWith("cube.obj"));
    scene.walls = walls;
    try {
      app::createSimulation(scene);
      ADD_FAILURE() << "a fluid box inside a solid mesh was taken";
    } catch (const sim::InputError& e) {
      EXPECT_EQ(e.pointer(), "/fluid/0");
      EXPECT_NE(std::string(e.what()).find("wholly inside the solid 'cube'"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(pointerOf("garbage.obj", message), "/meshes/0/file");
}

// `render --scene` draws the scene's solids as `run` and `play` do (here a 3D tank's floor and a box
// obstacle), with --static adding to them: the same snapshot and camera with and without the scene differ
// where the solids stand.
TEST(SceneGeometry, RenderWithASceneDrawsItsSolids) {
  const fs::path dir_ = scratch("render_scene");
  const std::string scene = (dir_ / "scene.json").string();
  std::ofstream(scene) << R"({
    "format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.04,
    "time": {"end": 0.02, "output_interval": 0.02}, "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0, 0], "max": [1.0, 0.6, 0.6], "open": ["top"], "wall_layers": 1, "dummy_layers": 2},
    "fluid": [{"min": [0, 0, 0], "max": [0.2, 0.6, 0.3]}],
    "obstacles": [{"min": [0.5, 0.1, 0], "max": [0.8, 0.5, 0.4]}],
    "viewer": {"position": [0.5, -1.5, 0], "look_at": [0.5, 0.3, 0.2]}
  })";
  ASSERT_EQ(test::run("simulate " + scene + " --out " + (dir_ / "out").string() + " --quiet").code, 0);
  const std::string vtu = (dir_ / "out" / "particles_00001.vtu").string();
  const std::string camera = " --size 96x64 --viewer 0.5,-1.5,0.8 --look-at 0.5,0.3,0.2";
  test::Result r = test::run("render --snapshot " + vtu + camera + " --out " + (dir_ / "bare.png").string());
  ASSERT_EQ(r.code, 0) << r.output;
  r = test::run("render --snapshot " + vtu + " --scene " + scene + camera + " --out " +
                (dir_ / "scene.png").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const render::Image bare = render::readPng((dir_ / "bare.png").string());
  const render::Image withScene = render::readPng((dir_ / "scene.png").string());
  const auto c = render::compareImages(bare, withScene, 24);
  std::printf("render --scene: %.1f %% of the pixels differ from the render without it\n",
              100.0 * c.differingFraction);
  EXPECT_GT(c.differingFraction, 0.05) << "the obstacle and the tank's floor are not drawn";
}

namespace {

/// Compares `image` with tests/app/golden/NAME.png (8 levels in at most 1 % of the pixels), or rewrites
/// the golden with MPSCAVE_UPDATE_GOLDENS=1; a mismatch writes NAME.rendered.png and NAME.difference.png
/// into the working folder.
void expectGolden(const render::Image& image, const std::string& name) {
  const std::string golden = std::string(MPSCAVE_APP_GOLDEN_DIR) + "/" + name + ".png";
  if (const char* update = std::getenv("MPSCAVE_UPDATE_GOLDENS"); update && std::string(update) == "1") {
    render::writePng(image, golden);
    std::printf("rewrote %s\n", golden.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; scripts/update-goldens makes it";
  const render::ImageComparison c = render::compareImages(image, render::readPng(golden), 8);
  ASSERT_TRUE(c.sameSize) << "size differs from the golden";
  if (c.differingFraction > 0.01) {
    const std::string stem = fs::current_path().string() + "/" + name;
    render::writePng(image, stem + ".rendered.png");
    render::writePng(c.difference, stem + ".difference.png");
    ADD_FAILURE() << c.differing << " pixels (" << 100.0 * c.differingFraction
                  << " %) differ by more than 8, largest " << c.maxDifference << "; wrote " << stem
                  << ".rendered.png and .difference.png";
  }
}

}  // namespace

// dam_break_3d at t = 0.05 s through cave4 with the default head, the floor wall's left eye (the channel
// lies on the floor screen, 0.6 m in front of the viewer's feet): golden image
// tests/app/golden/dam_break_3d_cave4.png (tolerance 8 per channel, at most 1 % of pixels off: the water
// surface is rebuilt from a simulation, whose last bits may differ with the thread count).
// MPSCAVE_UPDATE_GOLDENS=1 rewrites it (scripts/update-goldens).
TEST(SceneGolden, DamBreak3dOnCave4) {
  const fs::path out = scratch("golden_cave4");
  const test::Result r =
      test::run("run " + asset("scenes/dam_break_3d.json") + " --display " + asset("displays/cave4.json") +
                " --offscreen --frames 2 --fps 20 --pixel-scale 0.6 --threads 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const render::Image image = render::readPng((out / "floor_left_00001.png").string());
  expectGolden(image, "dam_break_3d_cave4");
  // Not blank (a black or uniform frame would also match a bad golden): the luminance varies.
  double sum = 0.0, sum2 = 0.0;
  const std::size_t pixels = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  for (std::size_t i = 0; i < pixels; ++i) {
    const double y = 0.3 * image.rgba[4 * i] + 0.6 * image.rgba[4 * i + 1] + 0.1 * image.rgba[4 * i + 2];
    sum += y;
    sum2 += y * y;
  }
  const double mean = sum / static_cast<double>(pixels);
  EXPECT_GT(std::sqrt(std::max(0.0, sum2 / static_cast<double>(pixels) - mean * mean)), 20.0);
}

// A live run (`run`, the pipeline's simulation and surface threads behind the frames) ended by SIGINT stops
// as Escape stops it (app/Interrupt.hpp): the threads joined, the pipeline's report printed, summary.json
// written with "interrupted", exit 130. (Before: ended at once, no report, no summary.)
TEST(SceneGeometry, SigintEndsALiveRunWithItsReportAndSummary) {
  const fs::path out = scratch("interrupted_run");
  const mpscave::test::Result r = mpscave::test::runInterrupted(
      "run " + asset("scenes/flood_room.json") + " --display " + asset("displays/cave4.json") +
          " --offscreen --no-shadows --pixel-scale 0.05 --out " + (out / "frames").string(),
      out / "frames" / "floor_left_00003.png", "INT", out);
  EXPECT_EQ(r.code, 130) << r.output;
  EXPECT_NE(r.output.find("pipeline: {"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("interrupted by SIGINT"), std::string::npos) << r.output;
  std::stringstream summary;
  summary << std::ifstream(out / "frames" / "summary.json").rdbuf();
  EXPECT_NE(summary.str().find("\"interrupted\": \"SIGINT\""), std::string::npos) << summary.str();
  EXPECT_NE(summary.str().find("\"pipeline\""), std::string::npos);
}

// flood_room's door frame from inside the room, close to the doorway (the issue's "walking towards the
// door"): the jamb's inner face is one flat colour (its luminance varies by less than 3 levels over its
// middle), and the view matches tests/app/golden/flood_room_door.png. The walls' faces used to lie flush
// with the frame's (same depth: the jamb and the head's underside striped light and dark, a spread of 22
// levels); the walls now end inside the frame.
TEST(SceneGolden, FloodRoomDoorFrameHasNoStripes) {
  const fs::path out = scratch("golden_door");
  const test::Result r =
      test::run("run " + asset("scenes/flood_room.json") + " --display " + asset("displays/desktop.json") +
                " --offscreen --frames 1 --stereo mono --viewer 0.6,2.1,0 --look-at -0.3,1.5,1.2"
                " --pixel-scale 0.5 --out " +
                out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const render::Image image = render::readPng((out / "front_centre_00000.png").string());
  // The jamb's inner face: x from 43 % to 53 % of the width, y from 42 % to 90 % of the height.
  double sum = 0.0, sum2 = 0.0;
  int count = 0;
  for (int y = image.height * 42 / 100; y < image.height * 90 / 100; ++y)
    for (int x = image.width * 43 / 100; x < image.width * 53 / 100; ++x) {
      const std::uint8_t* p = &image.rgba[4 * (static_cast<std::size_t>(y) * image.width + x)];
      const double l = 0.3 * p[0] + 0.6 * p[1] + 0.1 * p[2];
      sum += l;
      sum2 += l * l;
      ++count;
    }
  const double mean = sum / count, spread = std::sqrt(std::max(0.0, sum2 / count - mean * mean));
  std::printf("the jamb's inner face: mean luminance %.1f, spread %.2f over %d pixels\n", mean, spread,
              count);
  EXPECT_LT(spread, 3.0);
  expectGolden(image, "flood_room_door");
}
