// Open boundaries and solid shapes: an inflow adds particles at the rate of its face and speed, only while
// it runs; an outflow removes what enters it; a solid given by its signed distance becomes wall and dummy
// particles, keeps fluid out of it, and bad inflow/mesh input is reported with its JSON pointer.
#include <gtest/gtest.h>

#include <cmath>

#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

// A 2D channel 1.0 x 0.4 m (open top and right) with an inflow at its left end: 0.1 m deep at 0.5 m/s,
// from 0 to 0.4 s.
const char* kChannel = R"({
  "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
  "time": {"end": 0.6, "max_dt": 0.002},
  "pressure": {"tolerance": 1e-4},
  "kernel": {"re_laplacian": 2.1},
  "tank": {"min": [0, 0], "max": [1.0, 0.4], "open": ["top", "right"], "wall_layers": 2, "dummy_layers": 1},
  "inflow": [{"min": [0.0, 0.0], "max": [0.05, 0.1], "velocity": [0.5, 0], "end": 0.4}],
  "outflow": [{"min": [0.6, -0.05], "max": [1.1, 0.45]}],
  "domain": {"min": [-0.05, -0.05], "max": [1.1, 0.45]}
})";

std::string edited(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

std::string errorPointer(const std::string& text, std::string* message = nullptr) {
  try {
    const Scene s = parseScene(text, "bad.json");
    Simulation::create(s);
  } catch (const InputError& e) {
    if (message) *message = e.what();
    return e.pointer();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

}  // namespace

TEST(OpenBoundary, InflowAddsParticlesAtItsRateWhileItRuns) {
  const Scene scene = parseScene(kChannel, "channel.json");
  auto sim = Simulation::create(scene);
  EXPECT_EQ(sim->particleCount(ParticleType::Fluid), 0u);
  // 10 particles per layer (0.1 m / l0), a layer per l0 / 0.5 m/s = 0.02 s: 500 particles per second.
  const double rate = 0.1 / 0.01 * 0.5 / 0.01;
  std::size_t emitted = 0, removed = 0;
  double checkedAt = 0.0;
  while (sim->time() < 0.6 - 1e-12) {
    const StepReport r = sim->step(0.6 - sim->time());
    emitted += r.emitted;
    removed += r.removed;
    if (sim->time() <= 0.4 + 1e-9) {
      // Up to t the layers due at 0, 0.02, ..., <= t have come (the one due at t itself before the next step).
      const double expected = rate * std::min(sim->time(), 0.4 - 1e-9);
      EXPECT_NEAR(static_cast<double>(emitted), expected, 10.0 + 1e-9) << "t = " << sim->time();
      checkedAt = sim->time();
    }
    EXPECT_EQ(sim->particleCount(ParticleType::Fluid) + removed, emitted);
  }
  EXPECT_GT(checkedAt, 0.39);
  EXPECT_NEAR(static_cast<double>(emitted), rate * 0.4, 10.0);  // and none after the inflow's end
  EXPECT_GT(removed, 0u) << "the water should have reached the outflow by 0.6 s";
  // The snapshot holds exactly the particles there are, fluid never inside the outflow box.
  const Snapshot s = sim->snapshot();
  std::size_t fluid = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.types[i] != ParticleType::Fluid) continue;
    ++fluid;
    EXPECT_LT(s.positions[i].x(), 0.6f + 0.5f * 0.01f * 2) << "a fluid particle inside the outflow";
  }
  EXPECT_EQ(fluid, sim->particleCount(ParticleType::Fluid));
}

TEST(OpenBoundary, InflowVelocityIsHeldInsideItsZone) {
  auto sim = Simulation::create(parseScene(kChannel, "channel.json"));
  while (sim->time() < 0.1 - 1e-12) sim->step(0.1 - sim->time());
  const Snapshot s = sim->snapshot();
  int inZone = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.types[i] == ParticleType::Fluid && s.positions[i].x() < 0.045f) {
      ++inZone;
      EXPECT_NEAR(s.velocities[i].x(), 0.5f, 1e-5f);
      EXPECT_NEAR(s.velocities[i].y(), 0.0f, 1e-5f);
    }
  EXPECT_GE(inZone, 30);
}

TEST(OpenBoundary, FluidSnapshotIsTheSnapshotsFluidInTheSameOrder) {
  // With particles added by the inflow and removed by the outflow (ids with gaps), the live pipeline's
  // snapshot for the surface holds the fluid of the whole snapshot, in its order, at the same positions.
  auto sim = Simulation::create(parseScene(kChannel, "channel.json"));
  std::size_t removed = 0;
  while (sim->time() < 0.45) removed += sim->step().removed;
  ASSERT_GT(removed, 0u);
  const Snapshot all = sim->snapshot(), fluid = sim->fluidSnapshot();
  ASSERT_EQ(fluid.size(), sim->particleCount(ParticleType::Fluid));
  std::size_t k = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all.types[i] != ParticleType::Fluid) continue;
    ASSERT_LT(k, fluid.size());
    EXPECT_EQ(fluid.types[k], ParticleType::Fluid);
    EXPECT_EQ(fluid.positions[k], all.positions[i]) << "fluid particle " << k;
    EXPECT_EQ(fluid.velocities[k], all.velocities[i]) << "fluid particle " << k;
    ++k;
  }
  EXPECT_EQ(k, fluid.size());
  EXPECT_EQ(fluid.time, all.time);
  EXPECT_EQ(fluid.l0, all.l0);
}

TEST(OpenBoundary, OutflowRemovesWaterThatEntersIt) {
  // A block of water moving right at 1 m/s into an outflow box: it empties, and what is left never lies
  // inside the box after a step.
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.01,
    "time": {"end": 0.3, "max_dt": 0.002}, "gravity": [0, 0],
    "fluid": [{"min": [0, 0], "max": [0.1, 0.05], "velocity": [1.0, 0]}],
    "outflow": [{"min": [0.15, -0.1], "max": [0.4, 0.2]}],
    "domain": {"min": [-0.05, -0.1], "max": [0.4, 0.2]}
  })",
                                 "out.json");
  auto sim = Simulation::create(scene);
  const std::size_t start = sim->particleCount(ParticleType::Fluid);
  EXPECT_EQ(start, 50u);
  std::size_t removed = 0;
  while (sim->time() < 0.3 - 1e-12) {
    removed += sim->step(0.3 - sim->time()).removed;
    EXPECT_EQ(sim->particleCount(ParticleType::Fluid), start - removed);
  }
  EXPECT_EQ(removed, start) << "all of the water left through the outflow";
}

TEST(OpenBoundary, BadInflowAndMeshInput) {
  std::string message;
  EXPECT_EQ(errorPointer(edited(kChannel, "\"velocity\": [0.5, 0]", "\"velocity\": [0.5, 0.1]"), &message),
            "/inflow/0/velocity");
  EXPECT_NE(message.find("one axis"), std::string::npos) << message;
  EXPECT_EQ(errorPointer(edited(kChannel, "\"end\": 0.4", "\"end\": 0.4, \"start\": 0.5")), "/inflow/0/end");
  // The zone reaching into the tank's floor overlaps its wall particles.
  EXPECT_EQ(errorPointer(edited(kChannel, "\"min\": [0.0, 0.0], \"max\": [0.05, 0.1]",
                                "\"min\": [0.0, -0.02], \"max\": [0.05, 0.1]"),
                         &message),
            "/inflow/0");
  EXPECT_NE(message.find("overlaps solid particles"), std::string::npos) << message;
  EXPECT_EQ(errorPointer(edited(kChannel, "\"outflow\"", "\"meshes\": [{\"file\": \"x.obj\"}], \"outflow\"")),
            "/meshes");
  EXPECT_EQ(errorPointer(edited(kChannel, ",\n  \"domain\": {\"min\": [-0.05, -0.05], \"max\": [1.1, 0.45]}", "")),
            "/domain");
  EXPECT_EQ(errorPointer(edited(kChannel, "\"inflow\"", "\"fluid\": [], \"x\": 0, \"inflow\"")), "/x");
}

TEST(SolidShape, BecomesWallAndDummyParticlesAndKeepsWaterOut) {
  // A ball of radius 0.1 m (signed distance |x - c| - r) under a falling block of water, on a floor.
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.02,
    "time": {"end": 0.2, "max_dt": 0.004},
    "pressure": {"tolerance": 1e-4}, "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [-0.2, -0.2, 0], "max": [0.2, 0.2, 0.5], "wall_layers": 2, "dummy_layers": 1},
    "fluid": [{"min": [-0.12, -0.12, 0.0], "max": [0.12, 0.12, 0.3]}]
  })",
                                 "ball.json");
  const Eigen::Vector3d centre(0.0, 0.0, 0.12);
  const double radius = 0.1;
  SolidShape ball;
  ball.name = "ball";
  ball.bounds = {centre - Eigen::Vector3d::Constant(radius + 0.02), centre + Eigen::Vector3d::Constant(radius + 0.02)};
  ball.distance = [&](const Eigen::Vector3d& p) { return (p - centre).norm() - radius; };
  // A scene without meshes given a shape (or one with meshes given none) is a caller error.
  EXPECT_THROW(Simulation::create(scene, {ball, ball}), std::invalid_argument);
  Scene withMesh = scene;
  withMesh.meshes.push_back(SolidMesh{});
  EXPECT_THROW(Simulation::create(withMesh), std::invalid_argument);

  auto sim = Simulation::create(withMesh, {ball});
  const Snapshot s = sim->snapshot();
  int walls = 0, dummies = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double phi = (s.positions[i].cast<double>() - centre).norm() - radius;
    const double l0 = 0.02, margin = 0.25 * l0;  // sites within l0/4 outside the surface are solid
    if (s.types[i] == ParticleType::Fluid) {
      EXPECT_GE(phi, margin - 1e-6) << "fluid placed inside the ball";
      continue;
    }
    if (phi >= margin) continue;  // the tank's walls
    if (s.types[i] == ParticleType::Wall) {
      ++walls;
      EXPECT_GT(phi, margin - 2 * l0 - 1e-6) << "a wall site deeper than two layers";
    } else {
      ++dummies;
      EXPECT_LE(phi, margin - 2 * l0 + 1e-6) << "a dummy site within the wall layers";
      EXPECT_GT(phi, margin - 3 * l0 - 1e-6) << "a dummy site deeper than the dummy layer";
    }
  }
  EXPECT_GT(walls, 400);  // two shells of about 310 and 180 sites
  EXPECT_GT(dummies, 60);  // one shell of radius 0.055 m
  // The water falls around the ball; no fluid centre ever gets inside it.
  while (sim->time() < 0.2 - 1e-12) {
    sim->step(0.2 - sim->time());
    const Snapshot now = sim->snapshot();
    for (std::size_t i = 0; i < now.size(); ++i) {
      if (now.types[i] != ParticleType::Fluid) continue;
      ASSERT_GT((now.positions[i].cast<double>() - centre).norm() - radius, 0.0)
          << "fluid particle inside the ball at t = " << sim->time();
    }
  }
}
