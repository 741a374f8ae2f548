#pragma once
// Particle kinds and the MPS kernel: weight function, lattice constants, and the discrete operators of
// docs/method.md section 3, written once and used by the simulation and the operator tests alike.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace mpscave::sim {

enum class ParticleType : std::uint8_t {
  Fluid = 0,  ///< water
  Wall = 1,   ///< solid, pressure solved with the fluid
  Dummy = 2,  ///< solid, completes the number density only
};

/// Bit mask of particle types an operator sums over.
using TypeMask = unsigned;
constexpr TypeMask maskOf(ParticleType t) {
  return 1u << static_cast<unsigned>(t);
}
constexpr TypeMask kAllTypes =
    maskOf(ParticleType::Fluid) | maskOf(ParticleType::Wall) | maskOf(ParticleType::Dummy);
constexpr TypeMask kPressureTypes = maskOf(ParticleType::Fluid) | maskOf(ParticleType::Wall);

/// MPS weight w(r) = re/r - 1 for 0 < r < re (Koshizuka & Oka 1996), from 1/r (weightOfInverse): the
/// pair operators reuse that one division for w/r^2. Lengths in any one unit.
inline double weightOfInverse(double inverseR, double re) {
  return re * inverseR - 1.0;
}
inline double weight(double r, double re) {
  return (r > 0.0 && r < re) ? weightOfInverse(1.0 / r, re) : 0.0;
}

/// Reference values from a particle deep inside the initial regular lattice (never hard-coded).
struct KernelConstants {
  double n0Gradient = 0;   ///< n0 with re_gradient (number density, gradient, divergence)
  double n0Laplacian = 0;  ///< n0 with re_laplacian
  double lambda = 0;       ///< sum |r|^2 w / sum w with re_laplacian, m^2
};

/// Lattice sums on the square (2D) or cubic (3D) lattice of spacing l0; radii in metres.
template <int Dim>
KernelConstants computeKernelConstants(double l0, double reGradient, double reLaplacian) {
  KernelConstants k;
  const int reach = static_cast<int>(std::ceil(std::max(reGradient, reLaplacian) / l0)) + 1;
  double sumW2 = 0.0;
  int idx[3] = {-reach, -reach, Dim == 3 ? -reach : 0};
  const int zEnd = Dim == 3 ? reach : 0;
  for (idx[0] = -reach; idx[0] <= reach; ++idx[0])
    for (idx[1] = -reach; idx[1] <= reach; ++idx[1])
      for (idx[2] = Dim == 3 ? -reach : 0; idx[2] <= zEnd; ++idx[2]) {
        const double r2 = l0 * l0 * (idx[0] * idx[0] + idx[1] * idx[1] + idx[2] * idx[2]);
        const double r = std::sqrt(r2);
        k.n0Gradient += weight(r, reGradient);
        const double wl = weight(r, reLaplacian);
        k.n0Laplacian += wl;
        sumW2 += r2 * wl;
      }
  k.lambda = sumW2 / k.n0Laplacian;
  return k;
}

/// Neighbours of one particle: indices into the particle arrays (CSR slice, self excluded).
struct NeighbourRange {
  const std::uint32_t* first;
  const std::uint32_t* last;
  const std::uint32_t* begin() const { return first; }
  const std::uint32_t* end() const { return last; }
};

/// One neighbour j of a particle i within the gradient radius (weight > 0), as the gradient-radius
/// operators read it.
template <int Dim>
struct PairRef {
  const Eigen::Matrix<double, Dim, 1>& r;  ///< x_j - x_i, m
  double wGradient;                        ///< w(|r|) with re_gradient
  double wOverR2;                          ///< wGradient / |r|^2, 1/m^2: the gradient operators' factor
  std::uint32_t j;
};

/// One neighbour j of a particle i within the Laplacian radius.
struct LaplacianPairRef {
  double w;  ///< w(|r|) with re_laplacian (> 0)
  std::uint32_t j;
};

/// The pairs of a range of particles, collected once per step and position set and then read by every
/// operator, stored column by column, two lists a particle, each in candidate (index) order: the pairs
/// within the gradient radius (r, w, w/r^2, j: number density, gradients, divergence, surface test) and
/// those within the Laplacian radius (w, j: the matrix, 12 bytes a pair). In 2D (radii 2.1 and 3.1 l0)
/// the gradient operators so read 13 pairs a particle, not 30. With one radius for both (`oneWeight`,
/// every 3D scene) the Laplacian list is the gradient list's columns, not a copy.
template <int Dim>
struct PairStore {
  std::vector<Eigen::Matrix<double, Dim, 1>> r;
  std::vector<double> wGradient, wOverR2;
  std::vector<std::uint32_t> j;
  std::vector<double> wLaplacian;         // empty with oneWeight
  std::vector<std::uint32_t> jLaplacian;  // empty with oneWeight
  bool oneWeight = false;                 ///< set before collecting: reGradient == reLaplacian
  std::size_t size() const { return j.size(); }
  void resize(std::size_t n) {
    r.resize(n);
    wGradient.resize(n);
    wOverR2.resize(n);
    j.resize(n);
    wLaplacian.resize(oneWeight ? 0 : n);
    jLaplacian.resize(oneWeight ? 0 : n);
  }
};

/// Pairs in [begin, begin + count) of columns, iterated as Ref (the two ranges below).
template <class Derived, class Ref>
struct ColumnRange {
  std::size_t count;
  struct Iterator {
    const Derived* range;
    std::size_t k;
    Ref operator*() const { return range->at(k); }
    Iterator& operator++() {
      ++k;
      return *this;
    }
    bool operator!=(const Iterator& o) const { return k != o.k; }
  };
  Iterator begin() const { return {static_cast<const Derived*>(this), 0}; }
  Iterator end() const { return {static_cast<const Derived*>(this), count}; }
  bool empty() const { return count == 0; }
};

/// Gradient-radius pairs first .. first + count of a PairStore.
template <int Dim>
struct PairRange : ColumnRange<PairRange<Dim>, PairRef<Dim>> {
  const Eigen::Matrix<double, Dim, 1>* r;
  const double* wGradient;
  const double* wOverR2;
  const std::uint32_t* j;

  PairRange(const PairStore<Dim>& store, std::size_t first, std::size_t n)
      : ColumnRange<PairRange<Dim>, PairRef<Dim>>{n},
        r(store.r.data() + first),
        wGradient(store.wGradient.data() + first),
        wOverR2(store.wOverR2.data() + first),
        j(store.j.data() + first) {}
  PairRef<Dim> at(std::size_t k) const { return {r[k], wGradient[k], wOverR2[k], j[k]}; }
};

/// Laplacian-radius pairs first .. first + count of a PairStore.
template <int Dim>
struct LaplacianPairRange : ColumnRange<LaplacianPairRange<Dim>, LaplacianPairRef> {
  const double* w;
  const std::uint32_t* j;

  LaplacianPairRange(const PairStore<Dim>& store, std::size_t first, std::size_t n)
      : ColumnRange<LaplacianPairRange<Dim>, LaplacianPairRef>{n},
        w((store.oneWeight ? store.wGradient : store.wLaplacian).data() + first),
        j((store.oneWeight ? store.j : store.jLaplacian).data() + first) {}
  LaplacianPairRef at(std::size_t k) const { return {w[k], j[k]}; }
};

/// How many pairs of each radius collectPairs() wrote.
struct PairCounts {
  std::size_t gradient = 0, laplacian = 0;
};

/// The MPS operators at particle i over its pairs of the types in `mask` (docs/method.md section 3).
template <int Dim>
struct Operators {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  using Pairs = PairRange<Dim>;

  /// phi_j read from a per-particle array: what the gradient operators read unless told otherwise.
  static auto phiAt(const std::vector<double>& phi) {
    return [&phi](const PairRef<Dim>& q) { return phi[q.j]; };
  }

  /// Writes the pairs of i among `candidates` within each radius to `out`'s two lists from index `at` on
  /// (in candidate order; `out` has room for all candidates); returns how many. Radii in m;
  /// out.oneWeight requires reGradient == reLaplacian (one list).
  static PairCounts collectPairs(std::size_t i, const std::vector<Vec>& x, NeighbourRange candidates,
                                 double reGradient, double reLaplacian, PairStore<Dim>& out, std::size_t at) {
    const double reach2 = std::pow(std::max(reGradient, reLaplacian), 2);
    const double gradient2 = reGradient * reGradient, laplacian2 = reLaplacian * reLaplacian;
    std::size_t k = at, m = at;
    for (std::uint32_t j : candidates) {
      const Vec r = x[j] - x[i];
      const double r2 = r.squaredNorm();
      if (r2 >= reach2 || r2 == 0.0) continue;
      // Only pairs of positive weight (a pair whose distance rounds to the radius has none). One division
      // a pair: w and w/r^2 both from 1/r (weight() computes w the same way, to the bit).
      const double d = std::sqrt(r2);
      const double inverse = 1.0 / d;
      const double wGradient = r2 < gradient2 && d < reGradient ? weightOfInverse(inverse, reGradient) : 0.0;
      if (wGradient > 0.0) {
        out.r[k] = r;
        out.wGradient[k] = wGradient;
        out.wOverR2[k] = wGradient * inverse * inverse;
        out.j[k++] = j;
      }
      const double wLaplacian =
          !out.oneWeight && r2 < laplacian2 && d < reLaplacian ? weightOfInverse(inverse, reLaplacian) : 0.0;
      if (wLaplacian > 0.0) {
        out.wLaplacian[m] = wLaplacian;
        out.jLaplacian[m++] = j;
      }
    }
    return {k - at, out.oneWeight ? k - at : m - at};
  }

  /// n_i = sum_j w(|r_ij|), gradient radius.
  static double numberDensity(const std::vector<ParticleType>& type, Pairs pairs, TypeMask mask = kAllTypes) {
    double n = 0.0;
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) n += q.wGradient;
    return n;
  }

  /// <grad phi>_i = (d/n0) sum_j (phi_j - phiRef) r_ij / |r_ij|^2 w; phiRef = phi_i for the plain gradient,
  /// the neighbourhood minimum for the minimum-pressure gradient.
  static Vec gradient(const std::vector<ParticleType>& type, const std::vector<double>& phi, double phiRef,
                      Pairs pairs, double n0, TypeMask mask) {
    return gradientOf(type, phiAt(phi), phiRef, pairs, n0, mask);
  }
  /// The same with phi_j = phiOf(pair).
  template <class PhiOf>
  static Vec gradientOf(const std::vector<ParticleType>& type, const PhiOf& phiOf, double phiRef, Pairs pairs,
                        double n0, TypeMask mask) {
    Vec g = Vec::Zero();
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) g += (phiOf(q) - phiRef) * q.wOverR2 * q.r;
    return g * (Dim / n0);
  }

  /// Smallest phi among i and its neighbours in `mask` within the gradient radius.
  static double neighbourhoodMinimum(std::size_t i, const std::vector<ParticleType>& type,
                                     const std::vector<double>& phi, Pairs pairs, TypeMask mask) {
    return neighbourhoodMinimumOf(phi[i], type, phiAt(phi), pairs, mask);
  }
  /// The same with phi_j = phiOf(pair) (a neighbour's value as particle i sees it) and phi_i = phiSelf.
  template <class PhiOf>
  static double neighbourhoodMinimumOf(double phiSelf, const std::vector<ParticleType>& type,
                                       const PhiOf& phiOf, Pairs pairs, TypeMask mask) {
    double m = phiSelf;
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) m = std::min(m, phiOf(q));
    return m;
  }

  /// (d/n0) sum_j w r_ij r_ij^T / |r_ij|^2: the identity on a full lattice. Its inverse applied to the
  /// gradient makes it exact for linear fields in any arrangement (Khayyer & Gotoh 2011).
  static Mat correctionMatrix(const std::vector<ParticleType>& type, Pairs pairs, double n0, TypeMask mask) {
    Mat m = Mat::Zero();
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) m += q.wOverR2 * q.r * q.r.transpose();
    return m * (Dim / n0);
  }

  /// gradient() and correctionMatrix() of the same pairs in one pass (the same sums, the same bits).
  struct GradientAndCorrection {
    Vec gradient;
    Mat correction;
  };
  static GradientAndCorrection gradientAndCorrection(const std::vector<ParticleType>& type,
                                                     const std::vector<double>& phi, double phiRef,
                                                     Pairs pairs, double n0, TypeMask mask) {
    return gradientAndCorrectionOf(type, phiAt(phi), phiRef, pairs, n0, mask);
  }
  /// The same with phi_j = phiOf(pair).
  template <class PhiOf>
  static GradientAndCorrection gradientAndCorrectionOf(const std::vector<ParticleType>& type,
                                                       const PhiOf& phiOf, double phiRef, Pairs pairs,
                                                       double n0, TypeMask mask) {
    // Entry by entry, the same products as g += (phi_j - phiRef) w/r^2 r and m += (w/r^2 r) r^T: the
    // expression form made the compiler assemble each outer product on the stack in pieces of one width
    // and read it back in another, a stall on every pair (half the correction's time, 3D).
    double g[Dim] = {}, m[Dim][Dim] = {};
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) {
        const double s = (phiOf(q) - phiRef) * q.wOverR2;
        double wr[Dim];
        for (int a = 0; a < Dim; ++a) {
          g[a] += s * q.r[a];
          wr[a] = q.wOverR2 * q.r[a];
        }
        for (int b = 0; b < Dim; ++b)
          for (int a = 0; a < Dim; ++a) m[a][b] += wr[a] * q.r[b];
      }
    GradientAndCorrection result;
    for (int a = 0; a < Dim; ++a) {
      result.gradient[a] = g[a] * (Dim / n0);
      for (int b = 0; b < Dim; ++b) result.correction(a, b) = m[a][b] * (Dim / n0);
    }
    return result;
  }

  /// Velocity gradient tensor G_ab = d v_a / d x_b, MPS estimate (its trace is the MPS divergence).
  static Mat velocityGradient(std::size_t i, const std::vector<ParticleType>& type, const std::vector<Vec>& v,
                              Pairs pairs, double n0, TypeMask mask) {
    Mat g = Mat::Zero();
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask)
        g += (v[q.j] - v[i]) * (q.wOverR2 * q.r.transpose());
    return g * (Dim / n0);
  }

  /// <div v>_i = (d/n0) sum_j (v_j - v_i) . r_ij / |r_ij|^2 w: the velocity gradient's trace, for a ninth
  /// of its products where only the divergence is wanted.
  static double divergence(std::size_t i, const std::vector<ParticleType>& type, const std::vector<Vec>& v,
                           Pairs pairs, double n0, TypeMask mask) {
    double d = 0.0;
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) d += (v[q.j] - v[i]).dot(q.r) * q.wOverR2;
    return d * (Dim / n0);
  }

  /// <Lap phi>_i = (2d / (lambda n0)) sum_j (phi_j - phi_i) w, Laplacian radius, for scalar or vector phi.
  template <class T>
  static T laplacian(std::size_t i, const std::vector<ParticleType>& type, const std::vector<T>& phi,
                     LaplacianPairRange<Dim> pairs, double n0, double lambda, TypeMask mask) {
    T sum = phi[i] - phi[i];
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) sum += (phi[q.j] - phi[i]) * q.w;
    return sum * (2.0 * Dim / (lambda * n0));
  }

  /// The same Laplacian straight from candidate neighbours and positions, for a single use at one set of
  /// positions (viscosity at U[n]), where collecting pairs first would cost more than it saves. Sums in
  /// candidate order, as laplacian() over collectPairs() does, so the two agree to the last bit.
  template <class T>
  static T laplacian(std::size_t i, const std::vector<ParticleType>& type, const std::vector<Vec>& x,
                     const std::vector<T>& phi, NeighbourRange candidates, double re, double n0,
                     double lambda, TypeMask mask) {
    const double re2 = re * re;
    T sum = phi[i] - phi[i];
    for (std::uint32_t j : candidates) {
      if (!(maskOf(type[j]) & mask)) continue;
      const double r2 = (x[j] - x[i]).squaredNorm();
      if (r2 >= re2 || r2 == 0.0) continue;
      sum += (phi[j] - phi[i]) * weight(std::sqrt(r2), re);
    }
    return sum * (2.0 * Dim / (lambda * n0));
  }

  /// Offset of the neighbours' centroid (within the gradient radius) from particle i: free-surface test.
  /// `wallSum` and `wallCount`: the offsets and number of virtual wall particles a distance wall adds.
  static Vec centroidOffset(const std::vector<ParticleType>& type, Pairs pairs, TypeMask mask = kAllTypes,
                            const Vec& wallSum = Vec::Zero(), double wallCount = 0.0) {
    Vec sum = wallSum;
    double count = wallCount;
    for (const auto& q : pairs)
      if (maskOf(type[q.j]) & mask) {
        sum += q.r;
        ++count;
      }
    return count > 0.0 ? Vec(sum / count) : Vec(Vec::Zero());
  }
};

}  // namespace mpscave::sim
