#include "mpscave/sim/Validation.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace mpscave::sim {

std::vector<std::pair<double, double>> readMartinMoyce(const std::string& path, double maxT) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<std::pair<double, double>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'T') continue;
    std::istringstream s(line);
    double t = 0, z = 0;
    char comma = 0;
    if (s >> t >> comma >> z && t <= maxT) out.emplace_back(t, z);
  }
  return out;
}

namespace {

double meanRelativeError(const std::vector<double>& ts, const std::vector<double>& zs,
                         const std::vector<std::pair<double, double>>& experiment, double shift) {
  auto zAt = [&](double t) {
    for (std::size_t k = 1; k < ts.size(); ++k)
      if (ts[k] >= t) {
        const double f = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
        return zs[k - 1] + f * (zs[k] - zs[k - 1]);
      }
    return zs.back();
  };
  double sum = 0;
  for (const auto& [t, z] : experiment) sum += std::abs(zAt(t + shift) / z - 1.0);
  return sum / static_cast<double>(experiment.size());
}

}  // namespace

FrontError surgeFrontError(const std::vector<double>& T, const std::vector<double>& Z,
                           const std::vector<std::pair<double, double>>& experiment, double maxShift) {
  if (T.size() < 2 || T.size() != Z.size() || experiment.empty())
    throw std::invalid_argument("surgeFrontError: need a front series and experimental points");
  FrontError e;
  e.unshifted = meanRelativeError(T, Z, experiment, 0.0);
  e.shifted = e.unshifted;
  for (double shift = -maxShift; shift <= maxShift + 1e-9; shift += 0.005) {
    const double x = meanRelativeError(T, Z, experiment, shift);
    if (x < e.shifted) {
      e.shifted = x;
      e.shift = shift;
    }
  }
  return e;
}

double probePressure(const Snapshot& s, const Eigen::Vector3d& point, double radius) {
  double sum = 0.0, weight = 0.0;
  const auto& p = s.fields.at("pressure");
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.types[i] != ParticleType::Fluid) continue;
    const double r = (s.positions[i].cast<double>() - point).norm();
    if (r >= radius) continue;
    const double w = radius / std::max(r, 1e-3 * radius) - 1.0;
    sum += w * p[i];
    weight += w;
  }
  return weight > 0 ? sum / weight : std::numeric_limits<double>::quiet_NaN();
}

double highFrequencyRms(const std::vector<double>& t, const std::vector<double>& v, double window) {
  if (t.size() != v.size() || t.size() < 3) return 0.0;
  double squares = 0.0;
  std::size_t n = 0, lo = 0, hi = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    while (hi < t.size() && t[hi] <= t[i] + 0.5 * window) sum += v[hi++];
    while (t[lo] < t[i] - 0.5 * window) sum -= v[lo++];
    const double mean = sum / static_cast<double>(hi - lo);
    squares += (v[i] - mean) * (v[i] - mean);
    ++n;
  }
  return std::sqrt(squares / static_cast<double>(n));
}

Eigen::Vector3d stillTankProbe(const Scene& scene) {
  const Box& box = scene.fluid.at(0).box;
  const int up = scene.dimension - 1;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int k = 0; k < scene.dimension; ++k) p[k] = 0.5 * (box.min[k] + box.max[k]);
  p[up] = box.min[up] + 2.0 * scene.l0;
  return p;
}

double hydrostaticPressure(const Scene& scene, const Eigen::Vector3d& point) {
  const int up = scene.dimension - 1;
  return scene.rho0 * -scene.gravity[up] * (scene.fluid.at(0).box.max[up] - point[up]);
}

ProbeStats probeStats(const std::vector<double>& t, const std::vector<double>& p, double exact, double settle,
                      double reference) {
  std::vector<double> st, sv;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= settle && std::isfinite(p[i])) {
      st.push_back(t[i]);
      sv.push_back(p[i]);
    }
  ProbeStats s;
  s.samples = st.size();
  if (st.size() < 3) return s;
  double sum = 0.0, squares = 0.0;
  for (double x : sv) {
    sum += x;
    squares += (x - exact) * (x - exact);
  }
  s.meanError = sum / static_cast<double>(sv.size()) / exact - 1.0;
  s.rmsError = std::sqrt(squares / static_cast<double>(sv.size())) / std::abs(exact);
  s.noise = highFrequencyRms(st, sv, 0.05) / reference;
  return s;
}

}  // namespace mpscave::sim
