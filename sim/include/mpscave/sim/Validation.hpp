#pragma once
// Measures shared by the validation tests and the accuracy study (bench/study.cpp): the dam-break surge
// front against Martin & Moyce (1952), a pressure probe, and the high-frequency part of a pressure
// signal (pressure noise).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "mpscave/sim/Scene.hpp"
#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::sim {

/// Experimental points (T, Z) of ../shared/data/martin_moyce_1952.csv with T <= maxT.
std::vector<std::pair<double, double>> readMartinMoyce(const std::string& path, double maxT);

struct FrontError {
  double unshifted = 0.0;  ///< mean |Z_sim(T) / Z_exp(T) - 1|
  double shifted = 0.0;    ///< the same with the best shift in T (the gate release's lag)
  double shift = 0.0;      ///< that shift, in T units (negative: the simulation leads)
};

/// The simulated front Z(T) (increasing T) against the experiment; the shift is searched in
/// [-maxShift, maxShift] in steps of 0.005.
FrontError surgeFrontError(const std::vector<double>& T, const std::vector<double>& Z,
                           const std::vector<std::pair<double, double>>& experiment, double maxShift = 0.35);

/// Pressure at `point`: the mean of the fluid particles' pressure within `radius`, weighted by the MPS
/// kernel radius / r - 1. NaN when no fluid particle is that close.
double probePressure(const Snapshot& snapshot, const Eigen::Vector3d& point, double radius);

/// RMS of the signal minus its centred running mean over `window` seconds: the part that changes faster
/// than the flow (pressure noise). Samples at increasing times t.
double highFrequencyRms(const std::vector<double>& t, const std::vector<double>& value, double window);

/// The still-tank probe of docs/accuracy.md: 2 l0 above the floor under the first fluid box's centre,
/// and the exact hydrostatic pressure there (the still surface is the box's top: particles sit at cell
/// centres, the P = 0 condition half a layer above the top ones).
Eigen::Vector3d stillTankProbe(const Scene& scene);
double hydrostaticPressure(const Scene& scene, const Eigen::Vector3d& point);

/// A probe signal's errors against an exact value, from `settle` seconds on: the time-averaged and the RMS
/// relative error, and the noise (highFrequencyRms over 0.05 s) relative to `reference`.
struct ProbeStats {
  double meanError = 0.0, rmsError = 0.0, noise = 0.0;
  std::size_t samples = 0;
};
ProbeStats probeStats(const std::vector<double>& t, const std::vector<double>& p, double exact, double settle,
                      double reference);

}  // namespace mpscave::sim
