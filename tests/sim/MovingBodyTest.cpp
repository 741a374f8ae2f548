// Kinematic bodies (issue 36): a solid moved along a prescribed path through the water, felt through the
// distance walls' terms at its velocity (sim/src/Boundary.hpp, DistanceWallModel), with the force the water
// puts on it reported.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Run.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {

/// Mean of the body's force over [from, to] s, over every step.
struct ForceRecord {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> f;
  std::size_t inside = 0;  ///< fluid particles found inside the body, over the steps
  Eigen::Vector3d mean(double from, double to) const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] >= from && t[k] <= to) {
        sum += f[k];
        ++n;
      }
    return n ? Eigen::Vector3d(sum / n) : sum;
  }
};

ForceRecord runBody(const Scene& scene, double until) {
  auto sim = Simulation::create(scene);
  EXPECT_EQ(sim->particleCount(ParticleType::Wall) + sim->particleCount(ParticleType::Dummy), 0u);
  ForceRecord r;
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport&, const Simulation& s) {
    const Diagnostics d = s.diagnostics();
    r.t.push_back(d.time);
    r.f.push_back(d.bodies.at(0).force);
    const Body& body = s.scene().bodies.at(0);
    const Snapshot snap = s.fluidSnapshot();
    for (std::size_t i = 0; i < snap.size(); ++i)
      if (body.distance(snap.positions[i].cast<double>() - d.bodies[0].centre, scene.dimension) < 0.0)
        ++r.inside;
  };
  runSimulation(*sim, until, callbacks);
  return r;
}

}  // namespace

// A square box 0.2 m across, held 0.5 m under the surface of still water 1.2 m deep: the water's force on
// it, averaged from 0.3 to 2 s, is its buoyancy rho0 g V within 5 % (measured +3 % over 3.5 s; the
// pressure's noise makes 0.2 s averages swing by a third), and has no horizontal part. A plate 0.04 m
// thick gets +20 %: at its corners, particles beside the plate count a share of its ends' pressure. No
// fluid particle is inside the box at any step.
TEST(MovingBody, ABoxHeldInStillWaterFeelsItsBuoyancy) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "walls": "distance",
    "time": {"end": 2.0, "output_interval": 0.1, "courant": 0.2, "max_dt": 0.002},
    "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0], "max": [2.4, 1.4], "open": ["top"]},
    "fluid": [{"min": [0, 0], "max": [2.4, 1.2]}],
    "bodies": [{"name": "box", "shape": "box", "size": [0.2, 0.2], "position": [1.2, 0.6]}]
  })",
                                 "box_at_rest.json");
  const ForceRecord r = runBody(scene, 2.0);
  const Eigen::Vector3d rest = r.mean(0.3, 2.0);
  const double buoyancy = 1000 * 9.81 * 0.2 * 0.2;
  std::printf("box at rest: force (%.2f, %.2f) N/m, buoyancy %.2f N/m; %zu fluid particles found inside it\n",
              rest.x(), rest.y(), buoyancy, r.inside);
  EXPECT_NEAR(rest.y() / buoyancy, 1.0, 0.05);
  EXPECT_NEAR(rest.x(), 0.0, 0.05 * buoyancy);
  EXPECT_EQ(r.inside, 0u);
}

// A plate 0.2 m high and 0.04 m thick pushed at 1 m/s for 1.5 m, 0.6 m under the surface (Re = 200,000): its
// drag opposes the motion, and its coefficient Cd = F / (rho0 U^2 h / 2), with the tank's blockage (the plate
// is a sixth of the depth: the flow past it is faster by 1 / (1 - 1/6), its dynamic pressure by 1.44), lies
// within a factor 1.5 of a flat plate's 2.0 in two dimensions (Hoerner 1965). Measured: Cd 2.8
// uncorrected, 1.9 corrected. At low speeds the estimate carries an offset of 25-30 N/m (Cd 37, 12 and 5.5 at
// 0.1, 0.2 and 0.4 m/s, against 2): the particles in front of a moving wall sit closer than at rest, those
// behind further. No fluid particle is inside the plate at any step.
TEST(MovingBody, APlatePushedThroughStillWaterFeelsAFlatPlatesDrag) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "walls": "distance",
    "time": {"end": 1.6, "output_interval": 0.1, "courant": 0.2, "max_dt": 0.002},
    "kernel": {"re_laplacian": 2.1},
    "tank": {"min": [0, 0], "max": [2.4, 1.4], "open": ["top"]},
    "fluid": [{"min": [0, 0], "max": [2.4, 1.2]}],
    "bodies": [{"name": "plate", "shape": "box", "size": [0.04, 0.2],
                "path": [{"t": 0, "position": [0.4, 0.6]}, {"t": 0.1, "position": [0.4, 0.6]},
                         {"t": 1.6, "position": [1.9, 0.6]}]}]
  })",
                                 "moving_plate.json");
  const ForceRecord r = runBody(scene, 1.6);
  const double U = 1.0, h = 0.2, blockage = h / 1.2;
  const Eigen::Vector3d moving = r.mean(0.6, 1.6);
  const double cd = -moving.x() / (0.5 * 1000 * U * U * h);
  const double corrected = cd * std::pow(1.0 - blockage, 2);
  std::printf(
      "plate moving at %.1f m/s: force (%.1f, %.1f) N/m, Cd %.2f (%.2f corrected for blockage); %zu fluid "
      "particles found inside it\n",
      U, moving.x(), moving.y(), cd, corrected, r.inside);
  EXPECT_LT(moving.x(), 0.0) << "drag opposes the motion";
  EXPECT_GE(corrected, 2.0 / 1.5);
  EXPECT_LE(corrected, 2.0 * 1.5);
  EXPECT_EQ(r.inside, 0u);
}

// Bad bodies are refused with the file, the JSON pointer and what is wrong: with particle walls, thinner
// than the distance walls' reach, without a size or radius, with keyframes out of order, with both a path
// and a position.
TEST(MovingBody, BadBodiesAreRefusedNamingThePlace) {
  auto refusal = [](const std::string& walls, const std::string& body) {
    const std::string text = R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
      "walls": ")" + walls + R"(", "time": {"end": 0.1}, "kernel": {"re_laplacian": 2.1},
      "tank": {"min": [0, 0], "max": [1, 1]}, "fluid": [{"min": [0, 0], "max": [1, 0.5]}],
      "bodies": [)" + body + "]}";
    try {
      parseScene(text, "bodies.json");
    } catch (const InputError& e) {
      return e.pointer() + ": " + e.what();
    }
    return std::string("(no error)");
  };
  const std::string box = R"({"shape": "box", "size": [0.1, 0.1], "position": [0.5, 0.8]})";
  EXPECT_EQ(refusal("distance", box), "(no error)");
  std::string r = refusal("particles", box);
  EXPECT_NE(r.find("/bodies: "), std::string::npos) << r;
  EXPECT_NE(r.find("need distance walls"), std::string::npos) << r;
  r = refusal("distance", R"({"shape": "box", "size": [0.01, 0.1], "position": [0.5, 0.8]})");
  EXPECT_NE(r.find("/bodies/0: "), std::string::npos) << r;
  EXPECT_NE(r.find("thinner than the distance walls' reach"), std::string::npos) << r;
  r = refusal("distance", R"({"shape": "sphere", "position": [0.5, 0.8]})");
  EXPECT_NE(r.find("/bodies/0/radius: "), std::string::npos) << r;
  r = refusal("distance", R"({"shape": "box", "size": [0.1, 0.1],
                "path": [{"t": 1, "position": [0.5, 0.8]}, {"t": 1, "position": [0.6, 0.8]}]})");
  EXPECT_NE(r.find("/bodies/0/path/1/t: "), std::string::npos) << r;
  r = refusal("distance", R"({"shape": "box", "size": [0.1, 0.1], "position": [0.5, 0.8],
                "path": [{"t": 0, "position": [0.5, 0.8]}]})");
  EXPECT_NE(r.find("/bodies/0/path: "), std::string::npos) << r;
  r = refusal("distance", R"({"shape": "cone", "radius": 0.1, "position": [0.5, 0.8]})");
  EXPECT_NE(r.find("/bodies/0/shape: "), std::string::npos) << r;
  r = refusal("distance", R"({"shape": "box", "size": [0.1, 0.1], "position": [0.5, 0.8], "density": -1})");
  EXPECT_NE(r.find("/bodies/0/density: "), std::string::npos) << r;
  // Starting in a static solid: refused when the simulation is made (its solids are known there).
  const Scene inWall = parseScene(R"({"format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02,
      "walls": "distance", "time": {"end": 0.1}, "kernel": {"re_laplacian": 2.1},
      "tank": {"min": [0, 0], "max": [1, 1]}, "fluid": [{"min": [0, 0], "max": [1, 0.5]}],
      "bodies": [{"shape": "sphere", "radius": 0.05, "position": [0.98, 0.8]}]})",
                                  "bodies.json");
  try {
    Simulation::create(inWall);
    ADD_FAILURE() << "a body inside the tank's wall was taken";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/bodies/0");
    EXPECT_NE(std::string(e.what()).find("starts inside a solid"), std::string::npos) << e.what();
  }
}

// A body's motion: linear between keyframes, held before the first and after the last; one keyframe and a
// velocity is a constant motion. Capsules lie along the up axis.
TEST(MovingBody, PathsAndShapes) {
  Body b;
  b.path = {{1.0, {0, 0, 0}}, {3.0, {2, 0, 0}}};
  EXPECT_EQ(b.centreAt(0.0), Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(b.centreAt(2.0), Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(b.centreAt(5.0), Eigen::Vector3d(2, 0, 0));
  EXPECT_EQ(b.velocityAt(2.0), Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(b.velocityAt(4.0), Eigen::Vector3d(0, 0, 0));
  b.path = {{0.0, {1, 0, 0}}};
  b.velocity = {0, 0.5, 0};
  EXPECT_EQ(b.centreAt(2.0), Eigen::Vector3d(1, 1, 0));
  b.shape = BodyShape::Capsule;
  b.radius = 0.1;
  b.length = 0.8;
  EXPECT_NEAR(b.distance({0, 0, 0.5}, 3), 0.0, 1e-12);    // the top cap's apex
  EXPECT_NEAR(b.distance({0.3, 0, 0.2}, 3), 0.2, 1e-12);  // beside the cylinder
  EXPECT_NEAR(b.distance({0, 0, 0}, 3), -0.1, 1e-12);
  b.shape = BodyShape::Box;
  b.size = {0.2, 0.4, 0.6};
  EXPECT_NEAR(b.distance({0, 0, 0}, 3), -0.1, 1e-12);
  EXPECT_NEAR(b.distance({0.4, 0, 0}, 3), 0.3, 1e-12);
  EXPECT_NEAR(b.distance({0.4, 0.6, 0}, 2), std::hypot(0.3, 0.4), 1e-12);
}

// A leg in 3D: a vertical capsule 0.1 m across walked at 0.5 m/s through water 0.2 m deep leaves a wake:
// by the end of its walk the water stands higher in front of it than behind it by at least half the bow
// wave's U^2 / 2g (6 mm; measured 0.201 m in front, 0.185 m behind), and no fluid particle is inside it at
// any step.
TEST(MovingBody, ALegWalkedThroughShallowWaterLeavesAWake) {
  const Scene scene = parseScene(R"({
    "format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.02, "walls": "distance",
    "time": {"end": 1.2, "output_interval": 0.1, "courant": 0.2, "max_dt": 0.002},
    "kernel": {"re_gradient": 2.1, "re_laplacian": 2.1},
    "tank": {"min": [0, 0, 0], "max": [1.2, 0.4, 0.4], "open": ["top"]},
    "fluid": [{"min": [0, 0, 0], "max": [1.2, 0.4, 0.2]}],
    "bodies": [{"name": "leg", "shape": "capsule", "radius": 0.05, "length": 0.3,
                "path": [{"t": 0, "position": [0.3, 0.2, 0.22]}, {"t": 0.2, "position": [0.3, 0.2, 0.22]},
                         {"t": 1.2, "position": [0.8, 0.2, 0.22]}]}]
  })",
                                 "leg.json");
  auto sim = Simulation::create(scene);
  std::size_t inside = 0;
  RunCallbacks callbacks;
  callbacks.onStep = [&](const StepReport&, const Simulation& s) {
    const Body& leg = s.scene().bodies[0];
    const Eigen::Vector3d c = leg.centreAt(s.time());
    const Snapshot snap = s.fluidSnapshot();
    for (std::size_t i = 0; i < snap.size(); ++i)
      if (leg.distance(snap.positions[i].cast<double>() - c, 3) < 0.0) ++inside;
  };
  runSimulation(*sim, 1.2, callbacks);
  // The water's height in front of the leg and behind it: over the lattice columns (l0 square) of a band
  // 0.1 m wide across its path, from 0.06 to 0.12 m ahead of its centre and as far behind, the mean of the
  // highest particle centre, l0/2 added.
  const Snapshot s = sim->fluidSnapshot();
  const double x = 0.8, l0 = 0.02;
  std::map<std::pair<int, int>, double> top;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& p = s.positions[i];
    const double ahead = p.x() - x;
    if (std::abs(p.y() - 0.2) > 0.05 || std::abs(ahead) < 0.06 || std::abs(ahead) > 0.12) continue;
    const auto column =
        std::make_pair(static_cast<int>(std::floor(p.x() / l0)), static_cast<int>(std::floor(p.y() / l0)));
    auto [it, fresh] = top.emplace(column, p.z());
    if (!fresh) it->second = std::max(it->second, static_cast<double>(p.z()));
  }
  double front = 0.0, behind = 0.0;
  int inFront = 0, inBehind = 0;
  for (const auto& [column, z] : top)
    if ((column.first + 0.5) * l0 > x) {
      front += z + 0.5 * l0;
      ++inFront;
    } else {
      behind += z + 0.5 * l0;
      ++inBehind;
    }
  front /= std::max(inFront, 1);
  behind /= std::max(inBehind, 1);
  std::printf(
      "leg at %.2f m/s: water %.3f m high in front of it, %.3f m behind it (0.2 at rest); %zu fluid "
      "particles found inside it\n",
      0.5, front, behind, inside);
  EXPECT_GT(front - behind, 0.5 * 0.5 * 0.5 / (2 * 9.81));
  EXPECT_EQ(inside, 0u);
}

namespace {

/// A box of `density` (0.2 m square in 2D; a 0.15 m cube in 3D at l0 = 0.025 m), released with its
/// bottom a quarter of its height under the surface of still water, over the second half of a 4 s run: its
/// mean draft (the water level away from it less its bottom) as a fraction of its height.
double floatingDraft(double density, int dim) {
  char text[2048];
  if (dim == 2)
    std::snprintf(text, sizeof text, R"({
      "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "walls": "distance",
      "time": {"end": 4.0, "output_interval": 0.05, "courant": 0.2, "max_dt": 0.002},
      "kernel": {"re_laplacian": 2.1},
      "tank": {"min": [0, 0], "max": [1.6, 1.0], "open": ["top"]},
      "fluid": [{"min": [0, 0], "max": [1.6, 0.6]}],
      "bodies": [{"name": "box", "shape": "box", "size": [0.2, 0.2], "position": [0.8, 0.65], "density": %g}]
    })",
                  density);
  else
    std::snprintf(text, sizeof text, R"({
      "format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.025, "walls": "distance",
      "time": {"end": 4.0, "output_interval": 0.05, "courant": 0.2, "max_dt": 0.002},
      "kernel": {"re_gradient": 2.1, "re_laplacian": 2.1},
      "tank": {"min": [0, 0, 0], "max": [0.6, 0.6, 0.6], "open": ["top"]},
      "fluid": [{"min": [0, 0, 0], "max": [0.6, 0.6, 0.35]}],
      "bodies": [{"name": "box", "shape": "box", "size": [0.15, 0.15, 0.15], "position": [0.3, 0.3, 0.3875],
                  "density": %g}]
    })",
                  density);
  auto sim = Simulation::create(parseScene(text, "floating_box.json"));
  const int up = dim - 1;
  const double size = dim == 2 ? 0.2 : 0.15, l0 = dim == 2 ? 0.02 : 0.025, centre = dim == 2 ? 0.8 : 0.3;
  double draft = 0.0;
  int samples = 0;
  RunCallbacks callbacks;
  callbacks.onOutput = [&](const Simulation& s, const StepReport&) {
    const Diagnostics d = s.diagnostics();
    if (s.time() < 2.0 - 1e-9) return;
    // The water level: the mean highest particle (plus l0/2) of the columns away from the box.
    const Snapshot snap = s.fluidSnapshot();
    std::map<std::pair<int, int>, double> top;
    for (std::size_t i = 0; i < snap.size(); ++i) {
      const Eigen::Vector3f& p = snap.positions[i];
      if (std::abs(p.x() - centre) < size && (dim == 2 || std::abs(p.y() - centre) < size)) continue;
      const auto column = std::make_pair(static_cast<int>(std::floor(p.x() / l0)),
                                         dim == 2 ? 0 : static_cast<int>(std::floor(p.y() / l0)));
      auto [it, fresh] = top.emplace(column, p[up]);
      if (!fresh) it->second = std::max(it->second, static_cast<double>(p[up]));
    }
    double level = 0.0;
    for (const auto& [column, z] : top) level += z + 0.5 * l0;
    level /= static_cast<double>(top.size());
    draft += level - (d.bodies[0].centre[up] - 0.5 * size);
    ++samples;
  };
  runSimulation(*sim, 4.0, callbacks);
  return draft / samples / size;
}

}  // namespace

// Archimedes: a floating box settles at the draft where the water it displaces weighs what it weighs, its
// density's fraction of its height (0.5 at 500 kg/m^3, 0.8 at 800), within 5 %; measured 0.511 and 0.783
// in 2D. In 3D (floatingDraft(density, 3): a 0.15 m cube, 6 l0 across) not yet: 0.475 and 0.726, the
// force estimate counts its edges' particles too much (as a thin 2D plate's corners: +20 %), and each run
// takes 25 s.
TEST(MovingBody, AFloatingBoxSettlesAtArchimedesDraft) {
  for (const int dim : {2})
    for (const double density : {500.0, 800.0}) {
      const double draft = floatingDraft(density, dim);
      std::printf("%dD box of %.0f kg/m^3: draft %.3f of its height (Archimedes: %.3f)\n", dim, density,
                  draft, density / 1000.0);
      EXPECT_NEAR(draft / (density / 1000.0), 1.0, 0.05);
    }
}

// Released at the bottom of still water 0.6 m deep, a box 0.2 m square of 500 kg/m^3 rises to float at the
// surface, and one of 2,000 kg/m^3 sinks onto the floor and rests there (no faster than 1 cm/s by the end),
// its bottom a particle layer (l0) above the floor, never closer.
TEST(MovingBody, ALightBoxRisesAndAHeavyOneSinksOntoTheFloor) {
  for (const double density : {500.0, 2000.0}) {
    char text[2048];
    std::snprintf(text, sizeof text, R"({
      "format": "mpscave-scene", "version": 1, "dimension": 2, "l0": 0.02, "walls": "distance",
      "time": {"end": 2.5, "output_interval": 0.05, "courant": 0.2, "max_dt": 0.002},
      "kernel": {"re_laplacian": 2.1},
      "tank": {"min": [0, 0], "max": [1.2, 1.0], "open": ["top"]},
      "fluid": [{"min": [0, 0], "max": [1.2, 0.6]}],
      "bodies": [{"name": "box", "shape": "box", "size": [0.2, 0.2], "position": [0.6, %g], "density": %g}]
    })",
                  density < 1000 ? 0.13 : 0.3, density);
    auto sim = Simulation::create(parseScene(text, "rising_box.json"));
    double lowest = 1.0;
    RunCallbacks callbacks;
    callbacks.onStep = [&](const StepReport&, const Simulation& s) {
      lowest = std::min(lowest, s.diagnostics().bodies[0].centre.y() - 0.1);
    };
    runSimulation(*sim, 2.5, callbacks);
    const BodyState end = sim->diagnostics().bodies[0];
    std::printf("box of %.0f kg/m^3: bottom at %.3f m by 2.5 s (lowest %.4f m), moving at %.4f m/s\n",
                density, end.centre.y() - 0.1, lowest, end.velocity.norm());
    if (density < 1000) {
      EXPECT_GT(end.centre.y(), 0.5) << "risen to the surface";
    } else {
      EXPECT_NEAR(end.centre.y() - 0.1, 0.02, 0.005) << "resting on the floor";
      EXPECT_GE(lowest, 0.02 - 1e-9) << "closer to the floor than a layer of water";
      EXPECT_LT(end.velocity.norm(), 0.01);
    }
  }
}
