// The collision model at steps long enough for particles to pass each other within one step: pairs
// that met during the step collide as well as pairs that are close at its end, and a second pass
// catches the particle that the first pass's push drove into a third one.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

/// Particles on one row of a 2D lattice (l0 = 0.02 m, sites at x = (k + 1/2) l0): a group of sites
/// first..last moving at vx.
struct Group {
  int first, last;
  double vx;
};
struct Row {
  std::vector<double> x, vx;  ///< by particle id: site by site, group by group
};
/// The row after one fixed step of dt, without gravity or viscosity.
Row afterOneStep(const std::vector<Group>& groups, double dt, int passes) {
  std::string fluid;
  std::vector<int> sites;
  for (const Group& g : groups) {
    fluid += (fluid.empty() ? "" : ", ") + std::string("{\"min\": [") + std::to_string(0.02 * g.first) +
             ", 0], \"max\": [" + std::to_string(0.02 * g.last + 0.021) + ", 0.021], \"velocity\": [" +
             std::to_string(g.vx) + ", 0]}";
    for (int k = g.first; k <= g.last; ++k) sites.push_back(k);
  }
  Scene scene =
      parseScene(R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "nu": 0,
    "time": {"end": 1.0, "step": "fixed", "dt": )" +
                     std::to_string(dt) + R"(}, "collision": {"passes": )" + std::to_string(passes) +
                     R"(}, "fluid": [)" + fluid + R"(], "domain": {"min": [-0.2, -0.2], "max": [0.4, 0.2]}})",
                 "row.json");
  scene.gravity.setZero();
  auto sim = Simulation::create(scene);
  const Snapshot before = sim->snapshot();
  EXPECT_EQ(before.positions.size(), sites.size());
  for (std::size_t k = 0; k < sites.size(); ++k)
    EXPECT_NEAR(before.positions[k].x(), 0.02 * sites[k] + 0.01, 1e-6);
  sim->step();
  const Snapshot after = sim->snapshot();
  Row row;
  for (std::size_t k = 0; k < sites.size(); ++k) {
    row.x.push_back(after.positions[k].x());
    row.vx.push_back(after.velocities[k].x());
  }
  return row;
}

}  // namespace

TEST(Collision, PairThatPassesThroughEachOtherWithinAStepCollides) {
  // 2 l0 apart, closing at 2 m/s for 23 ms: 2.3 l0, so at the step's end they would be 0.3 l0 past each
  // other (inside the collision distance, separating: the end-of-step test alone lets them through).
  const Row row = afterOneStep({{0, 0, 1.0}, {2, 2, -1.0}}, 0.023, 1);
  EXPECT_LT(row.x[0], row.x[1]) << "the pair passed through each other";
  // Head on, equal shares, restitution 0.2: each bounces back at 0.2 m/s.
  EXPECT_NEAR(row.vx[0], -0.2, 1e-6);  // the snapshot's floats
  EXPECT_NEAR(row.vx[1], 0.2, 1e-6);
  std::printf("after the step: x %.4f, %.4f m; vx %.3f, %.3f m/s\n", row.x[0], row.x[1], row.vx[0],
              row.vx[1]);
}

TEST(Collision, SecondPassStopsTheParticleThatTheFirstPushedIntoAThird) {
  // A (1 m/s) runs into B at rest 1.7 l0 into the step; the push sends B 1.02 l0 on, past C (at rest,
  // l0 beyond B). One pass leaves B past C; the second pass collides B with C.
  const Row one = afterOneStep({{0, 0, 1.0}, {2, 3, 0.0}}, 0.034, 1);
  EXPECT_GT(one.x[1], one.x[2]) << "the case should need a second pass";
  const Row two = afterOneStep({{0, 0, 1.0}, {2, 3, 0.0}}, 0.034, 2);
  EXPECT_LT(two.x[0], two.x[1]);
  EXPECT_LT(two.x[1], two.x[2]) << "B passed C";
  EXPECT_LT(two.vx[1], two.vx[2]);  // B and C move apart (A, slowed to 0.4 m/s, is 1.7 l0 behind B)
  EXPECT_NEAR(two.vx[0] + two.vx[1] + two.vx[2], 1.0, 1e-6);  // momentum kept
  std::printf("one pass: x %.4f, %.4f, %.4f m; two passes: x %.4f, %.4f, %.4f m, vx %.3f, %.3f, %.3f m/s\n",
              one.x[0], one.x[1], one.x[2], two.x[0], two.x[1], two.x[2], two.vx[0], two.vx[1], two.vx[2]);
}
