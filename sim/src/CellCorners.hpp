#pragma once
// The corners of a regular grid's cell and their multilinear (bilinear, trilinear) weights: the one loop
// the sampled fields (the meshes' distance, the distance walls' map) interpolate with.

namespace mpscave::sim {

/// Calls f(idx, w) for each of the 2^Dim corners of the cell whose lowest node is `base`: idx the corner's
/// node indices (3 entries, the unused ones 0), w its weight for the position `fraction` (0..1 per axis)
/// inside the cell.
template <int Dim, class F>
void forEachCellCorner(const long* base, const double* fraction, F&& f) {
  for (int corner = 0; corner < (1 << Dim); ++corner) {
    long idx[3] = {0, 0, 0};
    double w = 1.0;
    for (int a = 0; a < Dim; ++a) {
      const int bit = (corner >> a) & 1;
      idx[a] = base[a] + bit;
      w *= bit ? fraction[a] : 1.0 - fraction[a];
    }
    f(static_cast<const long*>(idx), w);
  }
}

}  // namespace mpscave::sim
