#pragma once
// Solids as signed distance fields: what a solid gives a fluid particle's MPS operators, without solid
// particles (docs/method-as-implemented.md, Walls: distance walls).
//
// A particle wall is a lattice of wall and dummy particles filling the solid; each fluid particle sums
// over those within its radii. Here the same sums come from the solid's signed distance phi (positive in
// the fluid), in two factors:
//   - the flat wall's sums as functions of the distance d (Harada et al. 2008's wall weight functions):
//     the discrete sums over a half-space lattice of virtual particles l0/2, 3 l0/2, ... behind the
//     surface, aligned with the particle, so that a fluid particle resting l0/2 in front of a flat wall
//     sees exactly what a particle wall would give it (tabulated once per kernel radius and l0);
//   - a shape factor from the solid's map: at nodes of the particles' lattice near the solids, the same
//     sums over the lattice sites around the node (spacing l0) weighted by how much of each site's cell
//     lies in the solid (antialiased from phi: 1 at l0/2 or deeper, 0 at l0/2 or further out), divided
//     by the same sums for the half-space of the node's own distance and normal. It is 1 (the normal,
//     for vectors) at any flat wall, of any orientation, exactly (both sums see the same pattern), and
//     says how a corner, an edge or a thin part differs from a flat wall: at a particle resting in a
//     box's inside corner it gives the particle wall's sums there exactly (Bender et al. 2019's volume
//     maps, on the particles' own lattice).
// The particle's terms are the shape factor interpolated (trilinear, from the nodes in front of the
// solids) at its position times the flat wall's function of its distance; the moment (the corrective
// matrix's share) is normalised by the number density, its trace.

#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "CellCorners.hpp"
#include "mpscave/sim/Particles.hpp"

namespace mpscave::sim {

/// A solid's share of fluid particle i's sums, over the virtual wall particles j a particle wall would
/// have there (r = x_j - x_i, m): gradient radius unless said.
template <int Dim>
struct WallTerms {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  double numberDensity = 0.0;    ///< sum w
  double count = 0.0;            ///< how many within the radius (the centroid test)
  Vec sumR = Vec::Zero();        ///< sum r (the centroid test), m
  Vec gradient = Vec::Zero();    ///< sum w r / |r|^2 (gradient and divergence), 1/m
  Mat moment = Mat::Zero();      ///< sum w r r^T / |r|^2 (the corrective matrix)
  double laplacianWeight = 0.0;  ///< sum w, Laplacian radius (viscosity)
  Vec laplacianR = Vec::Zero();  ///< sum w r, Laplacian radius (the Neumann pressure term), m
  Vec normal = Vec::Zero();      ///< the solid's outward unit normal (into the fluid)
  double distance = 0.0;         ///< m
  bool near = false;             ///< within a radius of a solid
  // Moving solids (kinematic bodies): their terms' velocity-weighted sums (zero for static solids).
  bool moving = false;                  ///< a moving solid is within a radius
  Vec laplacianVelocity = Vec::Zero();  ///< sum w v_j, Laplacian radius, m/s
  double gradientVelocity = 0.0;        ///< sum w v_j.r / |r|^2, 1/s
};

template <int Dim>
class DistanceWalls {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  /// The solids' signed distance at x (m, positive in the fluid) and its outward unit normal.
  using Distance = std::function<double(const Vec& x, Vec& normal)>;

  DistanceWalls() = default;

  /// The volume map over [lo, hi] (the domain) for spacing l0 and radii in metres; `lattice` is a point
  /// of the particles' initial lattice (a fluid particle's rest position): the map's nodes lie on that
  /// lattice. Builds in parallel (TBB); the solids are read through `distance` only while building and
  /// when queried.
  DistanceWalls(Distance distance, const Vec& lo, const Vec& hi, const Vec& lattice, double l0,
                double reGradient, double reLaplacian)
      : distance_(std::move(distance)), l0_(l0), reG_(reGradient), reL_(reLaplacian) {
    reMax_ = std::max(reG_, reL_);
    buildFlatTable();
    const double margin = reMax_ + 2.0 * l0_;
    std::size_t nodeCount = 1;
    for (int a = 0; a < Dim; ++a) {
      origin_[a] = lattice[a] + l0_ * std::floor((lo[a] - margin - lattice[a]) / l0_);
      size_[a] = static_cast<long>(std::ceil((hi[a] + margin - origin_[a]) / l0_)) + 1;
      nodeCount *= static_cast<std::size_t>(size_[a]);
    }
    buildMap(nodeCount);
  }

  bool empty() const { return values_.empty(); }

  /// A flat wall's sum w r / |r|^2 at distance d, its component along the wall's normal (negative: the
  /// virtual particles lie behind the surface), 1/m.
  double flatGradientAt(double d) const { return flatAt(d)[kFGradN]; }

  /// The solids' terms at x (near = false and zeros beyond every radius).
  WallTerms<Dim> at(const Vec& x) const {
    WallTerms<Dim> t;
    if (values_.empty()) return t;
    Vec n;
    const double d = distance_(x, n);
    if (!(d < reMax_)) return t;
    t.distance = d;
    t.normal = n;
    // The shape factor, trilinear over the node cell of x.
    long base[3] = {0, 0, 0};
    double f[3] = {0, 0, 0};
    for (int a = 0; a < Dim; ++a) {
      const double c = (x[a] - origin_[a]) / l0_;
      base[a] = std::clamp(static_cast<long>(std::floor(c)), 0L, size_[a] - 2);
      f[a] = std::clamp(c - static_cast<double>(base[a]), 0.0, 1.0);
    }
    // Nodes inside a solid take no part (their flat reference, a half-space covering most of the radius,
    // makes the ratio ill-conditioned at corners): the weights of the others are renormalised, so a
    // particle nearer the surface than the first node layer reads that layer's factor.
    std::array<double, kQ> shape{};
    double weights = 0.0;
    bool any = false;
    forEachCellCorner<Dim>(base, f, [&](const long* idx, double w) {
      const std::int32_t k = index_[flat(idx)];
      if (k == kInside || w == 0.0) return;
      weights += w;
      if (k == kFar) return;
      any = true;
      const float* v = values_.data() + static_cast<std::size_t>(k) * kQ;
      for (int q = 0; q < kQ; ++q) shape[q] += w * v[q];
    });
    if (!any) return t;
    for (double& v : shape) v /= weights;
    // Times the flat wall's discrete sums at the particle's distance.
    const FlatValues flatD = flatAt(d);
    t.numberDensity = shape[kZg] * flatD[kFZg];
    t.count = shape[kCount] * flatD[kFCount];
    t.laplacianWeight = shape[kZl] * flatD[kFZl];
    for (int a = 0; a < Dim; ++a) {
      t.sumR[a] = shape[kSumR + a] * -flatD[kFSumRn];
      t.gradient[a] = shape[kGrad + a] * -flatD[kFGradN];
      t.laplacianR[a] = shape[kLapR + a] * -flatD[kFLapRn];
    }
    for (int a = 0; a < Dim; ++a)
      for (int b = 0; b < Dim; ++b) t.moment(a, b) = shape[kMoment + sym(a, b)] * flatD[kFZg];
    t.near = t.numberDensity > 0.0 || t.laplacianWeight > 0.0;
    return t;
  }

 private:
  // Map quantities per node: scalars, then vectors and the symmetric moment.
  static constexpr int kSym = Dim * (Dim + 1) / 2;
  static constexpr int kZg = 0, kCount = 1, kSumR = 2, kGrad = 2 + Dim, kMoment = 2 + 2 * Dim;
  static constexpr int kZl = kMoment + kSym, kLapR = kZl + 1, kQ = kLapR + Dim;
  // Flat-wall values: scalars and the normal components of the vectors.
  static constexpr int kFZg = 0, kFCount = 1, kFSumRn = 2, kFGradN = 3, kFZl = 4, kFLapRn = 5, kF = 6;
  using FlatValues = std::array<double, kF>;

  static int sym(int a, int b) {
    if (a == b) return a;
    if (a > b) std::swap(a, b);
    return Dim == 2 ? 2 : (a == 0 ? 3 + b - 1 : 5);
  }

  /// Every sum's term for one virtual particle at r.
  std::array<double, kQ> termsOf(const Vec& r) const {
    std::array<double, kQ> q{};
    const double r2 = r.squaredNorm();
    if (r2 == 0.0) return q;
    const double len = std::sqrt(r2);
    const double wg = weight(len, reG_), wl = weight(len, reL_);
    q[kZg] = wg;
    if (len < reG_) {
      q[kCount] = 1.0;
      for (int a = 0; a < Dim; ++a) q[kSumR + a] = r[a];
    }
    for (int a = 0; a < Dim; ++a) {
      q[kGrad + a] = wg * r[a] / r2;
      q[kLapR + a] = wl * r[a];
      for (int b = a; b < Dim; ++b) q[kMoment + sym(a, b)] = wg * r[a] * r[b] / r2;
    }
    q[kZl] = wl;
    return q;
  }
  /// The flat values of terms q for a wall whose outward normal is n.
  static FlatValues project(const std::array<double, kQ>& q, const Vec& n) {
    FlatValues v{};
    v[kFZg] = q[kZg];
    v[kFCount] = q[kCount];
    v[kFZl] = q[kZl];
    for (int a = 0; a < Dim; ++a) {
      v[kFSumRn] += q[kSumR + a] * n[a];
      v[kFGradN] += q[kGrad + a] * n[a];
      v[kFLapRn] += q[kLapR + a] * n[a];
    }
    return v;
  }

  /// The discrete flat-wall sums, tabulated over the distance every l0/64 from kMinDistance l0 to the
  /// largest radius: virtual particles l0/2 + k l0 behind the surface, on the particle's lattice.
  void buildFlatTable() {
    // Nodes at l0/2 + k l0/64: a particle at rest on the lattice reads a node, not an interpolation.
    flatStep_ = l0_ / 64.0;
    flatMin_ = 0.5 * l0_ - flatStep_ * std::floor((0.5 - kMinDistance) * 64.0);
    const int count = static_cast<int>(std::ceil((reMax_ - flatMin_) / flatStep_)) + 2;
    flat_.assign(static_cast<std::size_t>(count), FlatValues{});
    const int reach = static_cast<int>(std::ceil(reMax_ / l0_)) + 1;
    Vec up = Vec::Zero();
    up[Dim - 1] = 1.0;
    for (int k = 0; k < count; ++k) {
      const double d = flatMin_ + k * flatStep_;
      FlatValues sum{};
      const int tEnd = Dim == 3 ? reach : 0;
      for (int layer = 0; layer <= reach; ++layer)
        for (int t0 = -reach; t0 <= reach; ++t0)
          for (int t1 = Dim == 3 ? -reach : 0; t1 <= tEnd; ++t1) {
            Vec r;
            r[0] = t0 * l0_;
            if (Dim == 3) r[1] = t1 * l0_;
            r[Dim - 1] = -(d + (layer + 0.5) * l0_);
            const FlatValues v = project(termsOf(r), up);
            for (int q = 0; q < kF; ++q) sum[q] += v[q];
          }
      flat_[static_cast<std::size_t>(k)] = sum;
    }
  }
  FlatValues flatAt(double d) const {
    const double c = (std::max(d, flatMin_) - flatMin_) / flatStep_;
    const auto k = static_cast<std::size_t>(c);
    if (k + 1 >= flat_.size()) return FlatValues{};
    const double f = c - static_cast<double>(k);
    FlatValues v;
    for (int q = 0; q < kF; ++q) v[q] = (1.0 - f) * flat_[k][q] + f * flat_[k + 1][q];
    return v;
  }

  /// How much of a lattice site's cell lies in the solid, the site phi from the surface: 1 at l0/2 or
  /// deeper (a particle wall's first layer), 0 at l0/2 or further out, linear between.
  double solidShare(double phi) const { return std::clamp(0.5 - phi / l0_, 0.0, 1.0); }

  void buildMap(std::size_t nodeCount) {
    // The lattice sites around a node within the largest radius, with their terms.
    const int reach = static_cast<int>(std::ceil(reMax_ / l0_));
    struct Tap {
      Vec r;
      std::array<double, kQ> terms;
    };
    std::vector<Tap> taps;
    {
      int k[3] = {0, 0, 0};
      const int zEnd = Dim == 3 ? reach : 0;
      for (k[2] = Dim == 3 ? -reach : 0; k[2] <= zEnd; ++k[2])
        for (k[1] = -reach; k[1] <= reach; ++k[1])
          for (k[0] = -reach; k[0] <= reach; ++k[0]) {
            Vec r;
            for (int a = 0; a < Dim; ++a) r[a] = l0_ * k[a];
            const double len = r.norm();
            if (len == 0.0 || len >= reMax_) continue;
            taps.push_back({r, termsOf(r)});
          }
    }
    // Nodes in front of a surface within the largest radius (and a cell's diagonal).
    index_.assign(nodeCount, kFar);
    std::vector<std::size_t> band;
    std::vector<double> bandDistance;
    std::vector<Vec> bandNormal;
    const double outside = reMax_ + l0_ * std::sqrt(static_cast<double>(Dim));
    for (std::size_t k = 0; k < nodeCount; ++k) {
      const Vec p = node(k);
      Vec n;
      const double d = distance_(p, n);
      if (!(d > 0.0)) {
        index_[k] = kInside;
      } else if (d < outside && n.squaredNorm() > 0.0) {
        index_[k] = static_cast<std::int32_t>(band.size());
        band.push_back(k);
        bandDistance.push_back(d);
        bandNormal.push_back(n);
      }
    }
    // Denominators below these (a thousandth of the flat wall's at contact) are no wall.
    FlatValues scale{};
    {
      Vec up = Vec::Zero();
      up[Dim - 1] = 1.0;
      for (const Tap& t : taps) {
        const FlatValues v = project(t.terms, up);
        for (int q = 0; q < kF; ++q) scale[q] += std::abs(solidShare(t.r.dot(up)) * v[q]);
      }
      for (double& v : scale) v *= 1e-3;
    }
    values_.assign(band.size() * kQ, 0.0f);
    tbb::parallel_for(std::size_t{0}, band.size(), [&](std::size_t b) {
      const Vec p = node(band[b]);
      const double d = bandDistance[b];
      const Vec& n = bandNormal[b];
      std::array<double, kQ> map{};
      FlatValues flat{};
      for (const Tap& t : taps) {
        Vec unused;
        const double solid = solidShare(distance_(Vec(p + t.r), unused));
        if (solid > 0.0)
          for (int q = 0; q < kQ; ++q) map[q] += solid * t.terms[q];
        // The half-space of the node's own distance and normal, on the same sites.
        const double flatSolid = solidShare(d + t.r.dot(n));
        if (flatSolid > 0.0) {
          const FlatValues v = project(t.terms, n);
          for (int q = 0; q < kF; ++q) flat[q] += flatSolid * v[q];
        }
      }
      float* out = values_.data() + b * kQ;
      auto ratio = [&](double value, int fq) {
        const double den = fq == kFZg || fq == kFCount || fq == kFZl ? flat[fq] : -flat[fq];
        if (!(std::abs(den) > scale[fq])) return 0.0f;
        return static_cast<float>(std::clamp(value / den, -kMaxShape, kMaxShape));
      };
      out[kZg] = ratio(map[kZg], kFZg);
      out[kCount] = ratio(map[kCount], kFCount);
      out[kZl] = ratio(map[kZl], kFZl);
      for (int a = 0; a < Dim; ++a) {
        out[kSumR + a] = ratio(map[kSumR + a], kFSumRn);
        out[kGrad + a] = ratio(map[kGrad + a], kFGradN);
        out[kLapR + a] = ratio(map[kLapR + a], kFLapRn);
      }
      // The moment over the flat wall's number density (its trace), so that a particle multiplies it back
      // by its own.
      for (int q = 0; q < kSym; ++q) out[kMoment + q] = ratio(map[kMoment + q], kFZg);
    });
  }

  Vec node(std::size_t k) const {
    Vec p;
    for (int a = 0; a < Dim; ++a) {
      p[a] = origin_[a] + l0_ * static_cast<double>(k % static_cast<std::size_t>(size_[a]));
      k /= static_cast<std::size_t>(size_[a]);
    }
    return p;
  }

  std::size_t flat(const long* idx) const {
    std::size_t k = 0;
    for (int a = Dim - 1; a >= 0; --a)
      k = k * static_cast<std::size_t>(size_[a]) + static_cast<std::size_t>(idx[a]);
    return k;
  }

  /// The flat table's smallest distance, in l0: closer particles (the guard pushes them back out) read it.
  static constexpr double kMinDistance = 0.05;
  /// index_ of a node inside a solid, and of one beyond every radius.
  static constexpr std::int32_t kInside = -2, kFar = -1;
  /// Bound on a shape factor (a corner gives at most a few flat walls' worth).
  static constexpr double kMaxShape = 16.0;

  Distance distance_;
  double l0_ = 1.0, reG_ = 1.0, reL_ = 1.0, reMax_ = 1.0;
  Vec origin_ = Vec::Zero();
  long size_[3] = {1, 1, 1};
  std::vector<std::int32_t> index_;  // node -> band slot, kFar or kInside
  std::vector<float> values_;        // kQ shape factors per band node
  std::vector<FlatValues> flat_;
  double flatStep_ = 1.0, flatMin_ = 0.0;
};

}  // namespace mpscave::sim
