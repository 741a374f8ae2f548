// Failure detection: a blow-up or a particle leaving the domain stops the run with a message naming
// the step, the particle and the quantity.
#include <gtest/gtest.h>

#include "SimTestSupport.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

TEST(Failure, TooLargeFixedStepIsCaughtAndNamed) {
  Scene scene = test::shippedScene("dam_break_2d.json");
  scene.stepMode = TimeStepMode::Fixed;
  scene.fixedDt = 0.02;  // far beyond any stable step at l0 = 4 mm
  auto sim = Simulation::create(scene);
  std::size_t outputs = 0;
  RunCallbacks callbacks;
  callbacks.onOutput = [&](const Simulation&, const StepReport&) { ++outputs; };
  try {
    runSimulation(*sim, 1.0, callbacks);
    FAIL() << "the run should have failed";
  } catch (const SimulationFailure& f) {
    const std::string message = f.what();
    EXPECT_GT(f.step(), 0);
    EXPECT_NE(message.find("step " + std::to_string(f.step())), std::string::npos);
    EXPECT_FALSE(f.quantity().empty());
    if (f.particle() != SimulationFailure::kNoParticle) {
      EXPECT_NE(message.find("particle " + std::to_string(f.particle())), std::string::npos);
    }
    std::printf("reported: %s\n", message.c_str());
  }
  EXPECT_GE(outputs, 1u);  // the initial output was delivered before the failure
}

TEST(Failure, ParticleLeavingTheDomain) {
  Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
    "time": {"end": 1.0},
    "fluid": [{"min": [0, 0], "max": [0.1, 0.1], "velocity": [3, 0]}],
    "domain": {"min": [-0.1, -0.1], "max": [0.3, 0.3]}
  })",
                           "fly.json");
  scene.gravity.setZero();
  auto sim = Simulation::create(scene);
  try {
    runSimulation(*sim, 1.0, {});
    FAIL() << "the block should have left the domain";
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.quantity(), "position");
    EXPECT_NE(f.particle(), SimulationFailure::kNoParticle);
    EXPECT_NE(std::string(f.what()).find("left the domain"), std::string::npos);
  }
}

// A step so large that a particle's predicted position U* = U + dt V* lies beyond the neighbour grid (the
// domain and its margin) stops before the grid bins it (binning it read and wrote outside the grid's
// arrays: the 2D dam break at a fixed 4 ms step, under AddressSanitizer). The last good state is kept.
TEST(Failure, PredictionBeyondTheGridStopsBeforeTheListing) {
  Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
    "time": {"end": 1.0, "step": "fixed", "dt": 0.01},
    "fluid": [{"min": [0, 0], "max": [0.1, 0.1], "velocity": [100, 0]}],
    "domain": {"min": [-0.1, -0.1], "max": [0.3, 0.3]}
  })",
                           "far.json");
  scene.gravity.setZero();
  auto sim = Simulation::create(scene);
  const Snapshot before = sim->snapshot();
  try {
    sim->step();
    FAIL() << "a prediction 1 m beyond a 0.4 m domain should have stopped the step";
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.step(), 1);
    EXPECT_EQ(f.quantity(), "position");
    EXPECT_NE(f.particle(), SimulationFailure::kNoParticle);
    EXPECT_NE(std::string(f.what()).find("left the domain in the prediction"), std::string::npos) << f.what();
  }
  EXPECT_EQ(sim->stepCount(), 0);
  EXPECT_EQ(sim->snapshot().positions, before.positions);
}
