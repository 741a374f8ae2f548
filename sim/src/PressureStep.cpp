// Process 2 (docs/method.md): the source and the free surface, the pressure system and its solve, and
// the correction (MpsSimulation.hpp).

#include <algorithm>
#include <cmath>
#include <sstream>

#include "MpsSimulation.hpp"

namespace mpscave::sim {
namespace detail {

template <int Dim>
void MpsSimulation<Dim>::computeSourceAndSurface(double dt) {
  PhaseTimer timer(times_, PhaseTimes::NumberDensity);
  const std::size_t n = x_.size();
  source_.assign(n, 0.0);
  rhoStar_.resize(n);
  const double rho0 = scene_.rho0, n0 = k_.n0Gradient;
  const double relaxation = scene_.relaxation;
  const double beta = scene_.surfaceBeta, offsetLimit = scene_.surfaceCentroidOffset * l0_;
  const bool needDivergence = scene_.source != PressureSource::Density;
  const double seedBeta = scene_.surfaceSeedBeta;
  preparePairs();
  role_.resize(n);
  candidate_.assign(n, kNotCandidate);
  const bool walls = boundary_->hasTerms();
  if (walls) {
    wallTerms_.resize(n);
    wallNear_.assign(n, 0);
  }
  parallelFor(n, [&](std::size_t i) {
    role_[i] = Role::Excluded;
    if (type_[i] == ParticleType::Dummy || (mirroredWalls() && type_[i] == ParticleType::Wall)) {
      n_[i] = type_[i] == ParticleType::Wall ? wallDensity_[i] : n0;
      surface_[i] = 0;
      return;
    }
    // Collected here, read at once while they are in cache (the pairs of i serve i alone).
    collectPairsOf(i, xStar_);
    const PairRange<Dim> nb = pairs(i);
    const LaplacianPairRange<Dim> wide = laplacianPairs(i);
    // A wall with no fluid within a list radius has no list and is not in the system; its number density,
    // from the walls and dummies alone, still says whether it is surface (P = 0) to the wet walls next
    // to it.
    if (nb.empty() && wide.empty() && type_[i] == ParticleType::Wall) {
      n_[i] = wallDensity_[i];
      surface_[i] = n_[i] < beta * n0;
      if (surface_[i]) role_[i] = Role::Dirichlet;
      return;
    }
    // A distance wall's share, at U* as the pairs (its virtual particles have zero velocity).
    const WallTerms<Dim>* wall = nullptr;
    if (walls && type_[i] == ParticleType::Fluid) {
      wallTerms_[i] = boundary_->termsAt(xStar_[i]);
      wallNear_[i] = wallTerms_[i].near;
      if (wallNear_[i]) wall = &wallTerms_[i];
    }
    n_[i] = Ops::numberDensity(type_, nb) + (wall ? wall->numberDensity : 0.0);
    // Free surface (docs/method.md section 4): a candidate has a low number density, confirmed for fluid
    // by a one-sided neighbourhood (wall particles sit on a lattice: their number density alone is
    // reliable). Below seed_beta n0 a candidate is surface at once; above it, only if joined to such a
    // seed through candidates (joinCandidatesToSeeds).
    const bool candidate =
        n_[i] < beta * n0 && (type_[i] != ParticleType::Fluid ||
                              (wall ? Ops::centroidOffset(type_, nb, kAllTypes, wall->sumR, wall->count)
                                    : Ops::centroidOffset(type_, nb))
                                      .norm() > offsetLimit);
    surface_[i] = candidate && n_[i] < seedBeta * n0;
    // Beside a distance wall with no fluid neighbour in the Laplacian radius, a particle is spray on the
    // wall: its number density is the wall's, and as an unknown coupled to nothing but the dry wall its
    // pressure would be its source over a vanishing diagonal (a lone particle in a dam break's far corner
    // took 179 kPa and left at 24 m/s). It is surface.
    if (wall && !surface_[i]) {
      bool alone = true;
      for (auto q = wide.begin(); alone && q != wide.end(); ++q) alone = type_[(*q).j] != ParticleType::Fluid;
      if (alone) surface_[i] = 1;
    }
    candidate_[i] = candidate && !surface_[i] ? kCandidate : kNotCandidate;
    // Role in the pressure system. Surface particles are Dirichlet (P = 0; this includes wall particles
    // above the water line). Wall particles with no fluid within the Laplacian radius take no part, like
    // dummies: they touch no fluid operator.
    bool wet = type_[i] == ParticleType::Fluid;
    for (auto q = wide.begin(); !wet && q != wide.end(); ++q) wet = type_[(*q).j] == ParticleType::Fluid;
    role_[i] = surface_[i] ? Role::Dirichlet : wet ? Role::Unknown : Role::Excluded;
    double divergence = 0.0, rhoStar = rho0 * n_[i] / n0;
    if (scene_.densityEstimate == DensityEstimate::Deformation) {
      Mat g = Ops::velocityGradient(i, type_, vStar_, nb, n0, kPressureTypes);
      if (wall) g -= (Dim / n0) * vStar_[i] * wall->gradient.transpose();
      divergence = g.trace();
      rhoStar = rho_[i] / (Mat::Identity() + dt * g).determinant();  // eq. 22, previous step as reference
    } else if (needDivergence) {
      divergence = Ops::divergence(i, type_, vStar_, nb, n0, kPressureTypes);
      if (wall) divergence -= (Dim / n0) * vStar_[i].dot(wall->gradient);
      if (wall && wall->moving) divergence += (Dim / n0) * wall->gradientVelocity;  // the bodies' velocity
    }
    rhoStar_[i] = rhoStar;
    switch (scene_.source) {
      case PressureSource::Derived:  // eq. 37
        source_[i] = relaxation * (rho0 - rhoStar) * (1.0 / (dt * dt) + divergence / dt);
        break;
      case PressureSource::Density:  // eq. 34
        source_[i] = relaxation * (rho0 - rhoStar) / (dt * dt);
        break;
      case PressureSource::Divergence:
        source_[i] = rho0 / dt * divergence;
        break;
      case PressureSource::Mixed:  // Tanaka & Masunaga 2010
        source_[i] = rho0 / dt * divergence + scene_.gamma * (rho0 - rhoStar) / (dt * dt);
        break;
    }
  });
  joinCandidatesToSeeds();
}

template <int Dim>
void MpsSimulation<Dim>::joinCandidatesToSeeds() {
  // The free surface's particles are candidates in an unbroken chain, most of them seeds (n < seed_beta
  // n0): in 2D still water at l0 = 0.005 to 0.0125, 67-73 % of the top layer's candidates lie below 0.85
  // n0. A gap inside the water makes candidates too, one to four particles beside it with n from 0.94 to
  // 0.97 n0, joined to no seed; taken as surface (P = 0), each pulled the whole column's pressure down to
  // 24-60 % of rho0 g H for a step (2D still water at the Laplacian radius 2.1 l0). Here they stay in the
  // system, whose source closes the gap. First the candidates next to a seed, in parallel; then,
  // serially, the candidates joined to those (few: most candidates are seeds).
  const std::size_t n = x_.size();
  parallelFor(n, [&](std::size_t i) {
    if (candidate_[i] != kCandidate) return;
    for (const auto& q : pairs(i))
      if (surface_[q.j]) {
        candidate_[i] = kJoined;
        return;
      }
  });
  joined_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (candidate_[i] == kJoined) joined_.push_back(static_cast<std::uint32_t>(i));
  for (std::size_t k = 0; k < joined_.size(); ++k) {
    const std::uint32_t i = joined_[k];
    surface_[i] = 1;
    role_[i] = Role::Dirichlet;
    for (const auto& q : pairs(i))
      if (candidate_[q.j] == kCandidate) {
        candidate_[q.j] = kJoined;
        joined_.push_back(q.j);
      }
  }
}

template <int Dim>
void MpsSimulation<Dim>::excludeClustersWithoutDirichlet(StepReport& report) {
  // A cluster of unknowns with no Dirichlet particle in Laplacian reach makes the matrix singular. Walk
  // the matrix's couplings from the rows next to a Dirichlet particle; the rows not reached get P = 0
  // (their rows become the identity's, with a zero right-hand side: they couple to no reached row, so
  // the rest of the system stays as it is) and are reported.
  const auto rows = static_cast<std::size_t>(a_.rows());
  // Each row enters the queue once: room for all of them, kept from step to step (a growing queue, the
  // 3D dam break's 27,000 rows: 1.1 ms a step, 0.64 ms in place).
  queue_.resize(rows);
  reached_.assign(rows, 0);
  std::uint32_t* queue = queue_.data();
  std::uint8_t* reached = reached_.data();
  std::size_t tail = 0;
  for (std::size_t r = 0; r < rows; ++r)
    if (touchesDirichlet_[r]) {
      reached[r] = 1;
      queue[tail++] = static_cast<std::uint32_t>(r);
    }
  const int* outer = a_.outerIndexPtr();
  const int* inner = a_.innerIndexPtr();
  for (std::size_t k = 0; k < tail && tail < rows; ++k) {
    // The queue jumps through the matrix: fetch the columns of a row a few places ahead.
    if (k + 8 < tail) __builtin_prefetch(inner + outer[queue[k + 8]]);
    for (int q = outer[queue[k]]; q < outer[queue[k] + 1]; ++q) {
      const auto c = static_cast<std::uint32_t>(inner[q]);
      if (!reached[c]) {
        reached[c] = 1;
        queue[tail++] = c;
      }
    }
  }
  if (tail == rows) return;
  double* value = a_.valuePtr();
  for (std::size_t r = 0; r < rows; ++r)
    if (!reached[r]) {
      for (int q = outer[r]; q < outer[r + 1]; ++q)
        value[q] = static_cast<std::size_t>(inner[q]) == r ? 1.0 : 0.0;
      b_[static_cast<Eigen::Index>(r)] = 0.0;
      solution_[static_cast<Eigen::Index>(r)] = 0.0;
      const std::uint32_t i = rowParticle_[r];
      role_[i] = Role::Excluded;
      p_[i] = 0.0;
      ++report.isolatedParticles;
    }
}

template <int Dim>
void MpsSimulation<Dim>::assemble(double dt) {
  // -Lap P + (rho0 alpha / dt^2) P = -source, rows for the unknowns (fluid and wall, not surface).
  PhaseTimer timer(times_, PhaseTimes::Assembly);
  const std::size_t n = x_.size();
  rowParticle_.clear();
  row_.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (role_[i] == Role::Unknown) {
      row_[i] = static_cast<int>(rowParticle_.size());
      rowParticle_.push_back(static_cast<std::uint32_t>(i));
    }
  const std::size_t rows = rowParticle_.size();
  const double c = 2.0 * Dim / (k_.lambda * k_.n0Laplacian);
  const double diagonalShift = scene_.rho0 * scene_.compressibility / (dt * dt);

  std::vector<int> outer(rows + 1, 0);
  parallelFor(rows, [&](std::size_t r) {
    const std::size_t i = rowParticle_[r];
    int count = 1;
    for (const auto& q : laplacianPairs(i)) count += row_[q.j] >= 0;
    outer[r + 1] = count;
  });
  for (std::size_t r = 0; r < rows; ++r) outer[r + 1] += outer[r];

  a_.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(rows));
  // Room to grow: Eigen reallocates to the exact size (and the pages are fresh) whenever it grows, which
  // in a filling flow is every step.
  a_.data().resize(outer[rows], 0.25);
  a_.resizeNonZeros(outer[rows]);
  std::copy(outer.begin(), outer.end(), a_.outerIndexPtr());
  int* inner = a_.innerIndexPtr();
  double* value = a_.valuePtr();
  const bool mirrored = mirroredWalls();
  const bool walls = boundary_->hasTerms();
  b_.resize(static_cast<Eigen::Index>(rows));
  touchesDirichlet_.resize(rows);
  solution_.resize(static_cast<Eigen::Index>(rows));
  parallelFor(rows, [&](std::size_t r) {
    const std::size_t i = rowParticle_[r];
    int q = outer[r];
    int diagonalAt = -1;
    double diagonal = diagonalShift;
    bool dirichlet = false;
    // Pairs come in increasing index order (cell order), so columns stay sorted.
    double known = 0.0;  // mirrored walls' terms, moved to the right-hand side
    for (const auto& pair : laplacianPairs(i)) {
      const std::uint32_t j = pair.j;
      const double w = pair.w;
      if (mirrored && type_[j] != ParticleType::Fluid) {
        // P_j - P_i = rho0 g.r_ij where that leaves P_j >= 0 (at the previous step's P_i); above the
        // water, where it would not, the wall sees the air: P_j = 0, a Dirichlet neighbour.
        const double hydrostatic = boundary_->hydrostaticDifference(xStar_[j] - xStar_[i]);
        if (p_[i] + hydrostatic >= 0.0) {
          known += c * w * hydrostatic;
        } else {
          diagonal += c * w;
          dirichlet = true;
        }
        continue;
      }
      if (role_[j] == Role::Excluded) continue;
      diagonal += c * w;
      if (row_[j] < 0) {  // Dirichlet neighbour: P = 0
        dirichlet = true;
        continue;
      }
      if (diagonalAt < 0 && static_cast<std::size_t>(row_[j]) > r) diagonalAt = q++;
      inner[q] = row_[j];
      value[q++] = -c * w;
    }
    // A distance wall: its wet virtual particles' Neumann pressure known, its dry ones Dirichlet.
    if (walls && wallNear_[i]) boundary_->addToRow(p_[i], wallTerms_[i], c, known, diagonal, dirichlet);
    if (diagonalAt < 0) diagonalAt = q++;
    inner[diagonalAt] = static_cast<int>(r);
    value[diagonalAt] = diagonal;
    touchesDirichlet_[r] = dirichlet;
    b_[static_cast<Eigen::Index>(r)] = -source_[i] + known;
    solution_[static_cast<Eigen::Index>(r)] = p_[i];  // warm start from the previous pressure
  });
}

template <int Dim>
void MpsSimulation<Dim>::solve(StepReport& report) {
  PhaseTimer timer(times_, PhaseTimes::Solve);
  report.unknowns = rowParticle_.size() - report.isolatedParticles;  // isolated rows are the identity
  if (report.unknowns > 0) {
    const SolveReport s = solver_->solve(a_, b_, solution_);
    times_.solveSetupSeconds += s.setupSeconds;
    report.solverIterations = s.iterations;
    report.solverResidual = s.residual;
    if (!s.converged) {
      std::ostringstream detail;
      detail << solver_->name() << " did not converge: relative residual " << s.residual << " after "
             << s.iterations << " iterations (tolerance " << scene_.tolerance << ", " << report.unknowns
             << " unknowns); try a smaller time step";
      fail(kNone, "pressure", detail.str());
    }
  }
  const bool clamp = scene_.negativePressure == NegativePressure::Clamp;
  auto solved = [&](std::size_t i) { return row_[i] >= 0 ? solution_[row_[i]] : 0.0; };
  const std::size_t bad = firstWhere(x_.size(), [&](std::size_t i) { return !std::isfinite(solved(i)); });
  if (bad < x_.size()) fail(bad, "pressure", "not finite after the solve");
  parallelFor(x_.size(), [&](std::size_t i) { p_[i] = clamp ? std::max(solved(i), 0.0) : solved(i); });
}

template <int Dim>
void MpsSimulation<Dim>::correct(double dt) {
  // V[n+1] = V* - (dt/rho0) grad P with the minimum-pressure gradient; U[n+1] = U* + dt (V[n+1] - V*).
  PhaseTimer timer(times_, PhaseTimes::Correction);
  const double scale = dt / scene_.rho0;
  const bool walls = boundary_->hasTerms();
  const bool bodies = !scene_.bodies.empty();
  dv_.assign(x_.size(), Vec::Zero());
  parallelFor(x_.size(), [&](std::size_t i) {
    if (type_[i] != ParticleType::Fluid || driven_[i]) {
      x_[i] = xStar_[i];
      v_[i] = vStar_[i];
      return;
    }
    const PairRange<Dim> nb = pairs(i);
    if (mirroredWalls())
      dv_[i] = -scale * pressureGradient(i, nb, kAllTypes, [&](const PairRef<Dim>& q) {
        return type_[q.j] != ParticleType::Fluid ? mirroredPressure(i, q) : p_[q.j];
      });
    else
      dv_[i] = -scale * pressureGradient(i, nb, kPressureTypes, Ops::phiAt(p_),
                                         walls && wallNear_[i] ? &wallTerms_[i] : nullptr);
  });
  if (bodies) accumulateBodyForces();
  if (scene_.densityEstimate == DensityEstimate::Deformation) {
    // Carry the density through the correction: Rho[n+1] = Rho* / det(I + dt grad V'), V' = V[n+1] - V*.
    parallelFor(x_.size(), [&](std::size_t i) {
      if (type_[i] != ParticleType::Fluid) return;
      if (surface_[i]) {  // P = 0 holds the free surface at rest density; one-sided gradients would drift
        rho_[i] = scene_.rho0;
        return;
      }
      Mat g = Ops::velocityGradient(i, type_, dv_, pairs(i), k_.n0Gradient, kPressureTypes);
      if (walls && wallNear_[i]) g -= (Dim / k_.n0Gradient) * dv_[i] * wallTerms_[i].gradient.transpose();
      rho_[i] = rhoStar_[i] / (Mat::Identity() + dt * g).determinant();
    });
  }
  parallelFor(x_.size(), [&](std::size_t i) {
    if (type_[i] != ParticleType::Fluid || driven_[i]) return;
    v_[i] = vStar_[i] + dv_[i];
    x_[i] = xStar_[i] + dt * dv_[i];
    if (!solidBoxes_.clear(x_[i]) || !solidField_.empty()) keepOutOfSolids(i);
    if (bodies) boundary_->keepOutOfMovingSolids(x_[i], v_[i], kWallGuard * l0_, scene_.restitution);
  });
}

template <int Dim>
void MpsSimulation<Dim>::accumulateBodyForces() {
  // The water's pressure on body k, -integral of P n over its surface, from the fluid particles its terms
  // reach: each particle's pressure carried hydrostatically to the surface, P_i - rho0 (g.n) d, over the
  // area its share of the body's gradient sum stands for. A column of particles at rest on a flat wall,
  // l0/2, 3 l0/2, ... from it, with volumes l0^Dim, sums (Dim / n0) |sum w r / |r|^2| l0 to kappa per unit
  // area (the flat wall's table): F = (1 / kappa) sum_i l0^Dim (Dim / n0) P~_i sum_b w r / |r|^2 (that sum
  // points into the body). Plus the viscous drag of the body's virtual particles. Serial: few particles
  // touch a body.
  const auto* model = static_cast<const DistanceWallModel<Dim>*>(boundary_.get());
  const double volume = std::pow(l0_, Dim), mass = scene_.rho0 * volume;
  const double viscous = scene_.nu * 2.0 * Dim / (k_.lambda * k_.n0Laplacian);
  const double dimOverN0 = Dim / k_.n0Gradient;
  if (bodyForceScale_ == 0.0 && !model->bodies().empty()) {
    double kappa = 0.0;
    for (double d = 0.5 * l0_; d < reMax_; d += l0_)
      kappa -= dimOverN0 * model->bodies().front().map.flatGradientAt(d) * l0_;
    bodyForceScale_ = volume * dimOverN0 / kappa;
  }
  std::fill(bodyForce_.begin(), bodyForce_.end(), Vec::Zero());
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (type_[i] != ParticleType::Fluid || driven_[i] || !wallNear_[i] || !wallTerms_[i].moving) continue;
    for (std::size_t k = 0; k < bodyForce_.size(); ++k) {
      const WallTerms<Dim> b = model->bodyTermsAt(k, xStar_[i]);
      if (!b.near) continue;
      const double atSurface = p_[i] - scene_.rho0 * gravity_.dot(b.normal) * b.distance;
      bodyForce_[k] += bodyForceScale_ * atSurface * b.gradient;
      bodyForce_[k] -= mass * viscous * b.laplacianWeight * (model->bodies()[k].velocity - vStar_[i]);
    }
  }
}

// The members defined here, for both dimensions.
template void MpsSimulation<2>::computeSourceAndSurface(double dt);
template void MpsSimulation<2>::accumulateBodyForces();
template void MpsSimulation<3>::accumulateBodyForces();
template void MpsSimulation<3>::computeSourceAndSurface(double dt);
template void MpsSimulation<2>::joinCandidatesToSeeds();
template void MpsSimulation<3>::joinCandidatesToSeeds();
template void MpsSimulation<2>::excludeClustersWithoutDirichlet(StepReport& report);
template void MpsSimulation<3>::excludeClustersWithoutDirichlet(StepReport& report);
template void MpsSimulation<2>::assemble(double dt);
template void MpsSimulation<3>::assemble(double dt);
template void MpsSimulation<2>::solve(StepReport& report);
template void MpsSimulation<3>::solve(StepReport& report);
template void MpsSimulation<2>::correct(double dt);
template void MpsSimulation<3>::correct(double dt);

}  // namespace detail

}  // namespace mpscave::sim
