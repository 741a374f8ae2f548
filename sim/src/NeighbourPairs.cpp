// Sorting the particles into cell order, their neighbour lists and the pairs the operators read, and
// the lists made good again after the collisions (MpsSimulation.hpp).

#include <algorithm>
#include <cmath>

#include "MpsSimulation.hpp"

namespace mpscave::sim {
namespace detail {

template <int Dim>
void MpsSimulation<Dim>::sortAndListNeighbours() {
  PhaseTimer timer(times_, PhaseTimes::Neighbours);
  // Cells of a little over half the list radius: a search reaches two cells each way, also for a
  // rebuild after the collisions with a radius up to 4 % longer (a skin grown past fixed cells would
  // reach three: 2.7 times the candidates).
  listRadius_ = reMax_ + predictedSkin_ * l0_;
  grid_->setCellSize(0.52 * listRadius_);
  // Re-sort all particle arrays into cell order.
  grid_->computeOrder(xStar_, order_);
  // Into scratch arrays kept from step to step, then swapped: no allocation (and no fresh pages) per step.
  auto permute = [&](auto& v, auto& scratch) {
    scratch.resize(v.size());
    parallelFor(
        order_.size(), [&](std::size_t k) { scratch[k] = v[order_[k]]; }, 4096);
    v.swap(scratch);
  };
  permute(x_, scratchVec_);
  permute(v_, scratchVec_);
  permute(p_, scratchDouble_);
  permute(rho_, scratchDouble_);
  permute(wallDensity_, scratchDouble_);
  permute(type_, scratchType_);
  permute(id_, scratchId_);
  permute(xStar_, scratchVec_);
  permute(vStar_, scratchVec_);
  permute(driven_, scratchType2_);
  grid_->buildLists(xStar_, type_, listCentres(), listRadius_, nb_, maskOf(ParticleType::Wall), true);
  listsBuilt_ = true;
  if (scene_.nu > 0) listPositions_ = xStar_;
}

template <int Dim>
bool MpsSimulation<Dim>::listForViscosity(bool particlesChanged) {
  const bool reusable = listsBuilt_ && !particlesChanged;
  if (reusable) {
    const double moved = std::sqrt(
        parallelMax(x_.size(), [&](std::size_t i) { return (x_[i] - listPositions_[i]).squaredNorm(); }));
    if (reLap_ + 2.0 * moved < listRadius_) return false;
  }
  PhaseTimer timer(times_, PhaseTimes::Neighbours);
  listRadius_ = reLap_;
  grid_->buildLists(x_, type_, listCentres(), listRadius_, nb_, maskOf(ParticleType::Wall));
  return reusable;
}

template <int Dim>
void MpsSimulation<Dim>::preparePairs() {
  // Grown, never shrunk: resizing down and up again every step would value-initialise the tail each time.
  if (pairs_.size() < nb_.indices.size()) pairs_.resize(nb_.indices.size() + nb_.indices.size() / 4);
  pairCount_.assign(x_.size(), 0);
  laplacianPairCount_.assign(x_.size(), 0);
}

template <int Dim>
void MpsSimulation<Dim>::collectPairsOf(std::size_t i, const std::vector<Vec>& positions) {
  const PairCounts counts =
      Ops::collectPairs(i, positions, neighbours(i), reGrad_, reLap_, pairs_, nb_.offsets[i]);
  pairCount_[i] = static_cast<std::uint32_t>(counts.gradient);
  laplacianPairCount_[i] = static_cast<std::uint32_t>(counts.laplacian);
}

template <int Dim>
void MpsSimulation<Dim>::relistAfterCollisions(double dt, bool skinShort, StepReport& report) {
  // The lists hold the pairs within listRadius_ at U* before the collisions, which moved each particle by
  // dt |dv|: a pair's distance changed by at most the sum of its two moves, so every pair now within
  // reMax_ is still listed unless that sum passes the skin. Particles that moved more than half the skin
  // ("movers") are listed again, and so is every particle now within the list radius of one (it may lack
  // the mover). Without viscosity the skin is short (kLocalSkin): few particles move that far in their
  // collisions, and shorter lists make the pair phases cheaper (the knee-deep room at Courant 0.5: a skin
  // of 0.1 l0 instead of the 0.44 l0 that its worst collision set when all lists were made again, 39
  // candidates a particle instead of 61). With viscosity the lists also serve the next step's viscous
  // term when particles moved little (listForViscosity), so the skin follows how far they move.
  const std::size_t n = x_.size();
  const double skin = listRadius_ - reMax_;
  const double threshold2 = std::pow(0.5 * skin / dt, 2);
  movers_.clear();
  double fastest2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dv2 = dv_[i].squaredNorm();
    fastest2 = std::max(fastest2, dv2);
    if (dv2 > threshold2) movers_.push_back(static_cast<std::uint32_t>(i));
  }
  const bool viscous = scene_.nu > 0;
  if (!movers_.empty()) {
    PhaseTimer timer(times_, PhaseTimes::Neighbours);
    const double moved = dt * std::sqrt(fastest2);
    if (viscous || movers_.size() > n / 16) {
      // All lists, the skin widened to the furthest move, in the sort's bins (still in cell order): with
      // viscosity (see above), or when so many moved that a repair, which also lists each mover's
      // neighbours, would list most particles anyway.
      listRadius_ = reMax_ + 2.0 * moved + 0.01 * l0_;
      grid_->relist(xStar_, type_, listCentres(), listRadius_, nb_, maskOf(ParticleType::Wall), moved);
      if (viscous) listPositions_ = xStar_;
      report.neighbourListRebuilt = skinShort = true;
      report.relisted = n;
    } else {
      report.relisted = grid_->repair(xStar_, type_, listCentres(), listRadius_, nb_, moved, movers_);
    }
  }
  // The skin widens after a step that had to list all again (splashing flows move particles further in
  // their collisions) and narrows slowly while none has to.
  if (viscous)
    predictedSkin_ = skinShort ? std::min(0.5, 1.5 * predictedSkin_) : std::max(0.05, 0.98 * predictedSkin_);
  else
    predictedSkin_ = kLocalSkin;
}

// The members defined here, for both dimensions.
template void MpsSimulation<2>::sortAndListNeighbours();
template void MpsSimulation<3>::sortAndListNeighbours();
template bool MpsSimulation<2>::listForViscosity(bool particlesChanged);
template bool MpsSimulation<3>::listForViscosity(bool particlesChanged);
template void MpsSimulation<2>::preparePairs();
template void MpsSimulation<3>::preparePairs();
template void MpsSimulation<2>::collectPairsOf(std::size_t i, const std::vector<Vec>& positions);
template void MpsSimulation<3>::collectPairsOf(std::size_t i, const std::vector<Vec>& positions);
template void MpsSimulation<2>::relistAfterCollisions(double dt, bool skinShort, StepReport& report);
template void MpsSimulation<3>::relistAfterCollisions(double dt, bool skinShort, StepReport& report);

}  // namespace detail

}  // namespace mpscave::sim
