// Initial particles from a scene: fluid on the l0 lattice, tank walls with their open sides, obstacles
// with wall particles at the surface and dummy particles inside.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Particles.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

TEST(ParticleSetup, TankLayersOpenSidesAndObstacles) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
    "time": {"end": 0.1},
    "tank": {"min": [0, 0], "max": [0.2, 0.1], "open": ["top"], "wall_layers": 2, "dummy_layers": 2},
    "obstacles": [{"min": [0.12, 0], "max": [0.2, 0.08]}],
    "fluid": [{"min": [0, 0], "max": [0.1, 0.05], "velocity": [0.5, 0]}]
  })",
                                 "setup.json");
  auto sim = Simulation::create(scene);
  const Snapshot s = sim->snapshot();
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), 10u * 5u);
  int wallAboveTop = 0, obstacleWall = 0, obstacleDummy = 0, tankWall = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f p = s.positions[i];
    if (s.types[i] == ParticleType::Fluid) {
      EXPECT_NEAR(s.velocities[i][0], 0.5f, 1e-6);
      // On the lattice x = (k + 1/2) l0.
      EXPECT_NEAR(std::fmod(p[0] / 0.01f, 1.0f), 0.5f, 1e-3);
      continue;
    }
    if (p[1] > 0.1f) ++wallAboveTop;
    const bool inObstacle = p[0] > 0.12f && p[0] < 0.2f && p[1] > 0.0f && p[1] < 0.08f;
    if (inObstacle) {
      const float depth = std::min({p[0] - 0.12f, 0.2f - p[0], p[1] - 0.0f, 0.08f - p[1]});
      if (s.types[i] == ParticleType::Wall) {
        ++obstacleWall;
        EXPECT_LT(depth, 0.02f + 1e-4f);
      } else {
        ++obstacleDummy;
        EXPECT_GT(depth, 0.02f - 1e-4f);
      }
    } else if (s.types[i] == ParticleType::Wall) {
      ++tankWall;
    }
  }
  EXPECT_EQ(wallAboveTop, 0) << "the open top has no wall";
  EXPECT_GT(obstacleWall, 0);
  EXPECT_GT(obstacleDummy, 0);
  // Left wall: 2 layers x 10 rows, plus the bottom (2 layers under 0..0.12) and the corner block.
  EXPECT_GT(tankWall, 2 * 10 + 2 * 12);
}

TEST(ParticleSetup, DryWallsKeepTheNumberDensityOfTheirWalls) {
  // Walls with no fluid within a list radius get no neighbour list; their number density, from the walls
  // and dummies around them, still decides whether they are surface (P = 0) for the wet walls beside
  // them. The tank's walls reach 0.3 m above the water: at the top and the open edges they are surface.
  const Scene scene = test::shippedScene("dam_break_2d.json");
  auto sim = Simulation::create(scene);
  for (int k = 0; k < 3; ++k) sim->step();
  const Snapshot s = sim->snapshot();
  const auto& density = s.fields.at("number_density");  // n / n0
  const auto& surface = s.fields.at("surface");
  const double re = scene.reGradient * scene.l0, reach = 2.0 * re;
  // The reference the snapshot divides by: a lattice site's sum.
  const double n0 = computeKernelConstants<2>(scene.l0, re, scene.reLaplacian * scene.l0).n0Gradient;
  int dry = 0, dryAtSurface = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.types[i] != ParticleType::Wall) continue;
    double n = 0.0;
    bool nearFluid = false;
    for (std::size_t j = 0; j < s.size(); ++j) {
      const double r = (s.positions[j] - s.positions[i]).cast<double>().norm();
      if (s.types[j] == ParticleType::Fluid)
        nearFluid = nearFluid || r < reach;
      else if (j != i)
        n += weight(r, re);
    }
    if (nearFluid) continue;
    ++dry;
    EXPECT_NEAR(density[i], n / n0, 1e-5) << "wall particle " << i;
    EXPECT_EQ(surface[i] > 0.5f, n < scene.surfaceBeta * n0) << "wall particle " << i;
    dryAtSurface += surface[i] > 0.5f;
  }
  EXPECT_GT(dry, 500);
  EXPECT_GT(dryAtSurface, 50);
}

// A scene too large for the simulator is refused before anything is generated or allocated, with the key
// to change: an l0 far too small for its boxes (the lattice loops would run for hours), a domain whose
// neighbour grid or meshes' distance field would not fit in memory (std::bad_alloc before).
TEST(ParticleSetup, ScenesTooLargeAreRefusedAtOnce) {
  auto refusal = [](const Scene& scene, const std::vector<SolidShape>& solids = {}) {
    const auto start = std::chrono::steady_clock::now();
    try {
      Simulation::create(scene, solids);
    } catch (const InputError& e) {
      EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
      return std::make_pair(e.pointer(), std::string(e.what()));
    }
    ADD_FAILURE() << "no InputError";
    return std::make_pair(std::string(), std::string());
  };
  Scene fine = test::shippedScene("dam_break_2d.json");
  fine.l0 = 1e-7;
  const auto [l0Pointer, l0Message] = refusal(fine);
  EXPECT_EQ(l0Pointer, "/l0");
  EXPECT_NE(l0Message.find("at most 33554432 particles"), std::string::npos) << l0Message;

  Scene wide = test::shippedScene("dam_break_2d.json");
  wide.domain.min = Eigen::Vector3d(-1e6, -1e6, 0);
  wide.domain.max = Eigen::Vector3d(1e6, 1e6, 0);
  const auto [domainPointer, domainMessage] = refusal(wide);
  EXPECT_EQ(domainPointer, "/domain");
  EXPECT_NE(domainMessage.find("neighbour grid"), std::string::npos) << domainMessage;

  // 3D with a mesh: the grid fits (cells of 1.6 l0), the distance field every l0/2 would not.
  Scene room = test::shippedScene("dam_break_3d.json");
  room.domain.max = Eigen::Vector3d::Constant(250 * room.l0);  // 2.5 m across: 1000^3 samples
  room.domain.min = -room.domain.max;
  SolidShape block;
  block.name = "block";
  block.bounds = room.fluid.at(0).box;
  block.bounds.min.x() = block.bounds.max.x();
  block.bounds.max.x() += 2 * room.l0;
  block.distance = [](const Eigen::Vector3d&) { return 1.0; };
  room.meshes.resize(1);
  const auto [fieldPointer, fieldMessage] = refusal(room, {block});
  EXPECT_EQ(fieldPointer, "/domain");
  EXPECT_NE(fieldMessage.find("distance field"), std::string::npos) << fieldMessage;

  // 3D with distance walls: the grid fits (cells of 1.1 l0), the walls' map, a node every l0, would not.
  Scene distance = test::shippedScene("dam_break_3d.json");
  distance.walls = WallModel::Distance;
  distance.domain.max = Eigen::Vector3d::Constant(345 * distance.l0);  // 690 l0 across
  distance.domain.min = -distance.domain.max;
  const auto [mapPointer, mapMessage] = refusal(distance);
  EXPECT_EQ(mapPointer, "/domain");
  EXPECT_NE(mapMessage.find("distance walls' map"), std::string::npos) << mapMessage;

  // The shipped scenes are far inside the limits.
  for (const char* name : {"dam_break_2d.json", "dam_break_3d.json", "hydrostatic_2d.json"})
    EXPECT_NO_THROW(Simulation::create(test::shippedScene(name))) << name;
}
