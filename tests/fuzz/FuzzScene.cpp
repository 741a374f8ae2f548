// Scene text: parsed, and when it is small enough to set up in milliseconds, simulated for three steps.
#include <limits>

#include "FuzzSupport.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Simulation.hpp"

using namespace mpscave::sim;

namespace {
/// Lattice sites a box spans at l0 (a bound on its particles).
double sites(const Box& b, int dim, double l0, double grow) {
  double n = 1.0;
  for (int a = 0; a < dim; ++a) n *= (b.max[a] - b.min[a] + 2 * grow) / l0 + 3;
  return n;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Scene s;
  try {
    s = parseScene(mpscave::fuzz::text(data, size), "fuzz.json");
  } catch (const InputError&) {
    return 0;
  }
  if (!s.meshes.empty()) return 0;  // meshes need files and the render layer's level sets
  double total = 0.0;
  for (const auto& f : s.fluid) total += sites(f.box, s.dimension, s.l0, 0.0);
  if (s.tank) total += sites(s.tank->inner, s.dimension, s.l0, 5 * s.l0);
  for (const auto& o : s.obstacles) total += sites(o, s.dimension, s.l0, 0.0);
  if (!(total < 20000) || !(sites(s.domain, s.dimension, s.l0, 5 * s.l0) < 1e6)) return 0;
  try {
    auto sim = Simulation::create(s, {});
    for (int k = 0; k < 3; ++k) sim->step(std::numeric_limits<double>::infinity());
    (void)sim->snapshot();
    (void)sim->diagnostics();
  } catch (const InputError&) {
  } catch (const SimulationFailure&) {
  }
  return 0;
}
