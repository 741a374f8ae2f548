#pragma once
// Whether the simulation's parallel loops should run in place.

#include <tbb/global_control.h>

namespace mpscave::sim {

/// Whether TBB may use one thread only (`--threads 1`, global_control's max_allowed_parallelism): loops
/// then run in place, as they would on that thread anyway. A parallel_for split into tasks of 256
/// particles cost about 2 us more than the plain loop over the 2D dam break's 6,900 particles on one
/// thread, and a step runs some 30 such loops and the pressure solve some 100 more.
inline bool oneThread() {
  return tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism) == 1;
}

}  // namespace mpscave::sim
