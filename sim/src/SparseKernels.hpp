#pragma once
// Pieces shared by the pressure solve's passes.

#include <algorithm>
#include <vector>

namespace mpscave::sim {

/// The inner loop of every sparse pass of the pressure solve: the sum of value[p] * v[index[p]] over
/// [begin, end). Four partial sums: one running sum waits a floating-point add's latency per entry (an MPS
/// row has 30 and more), four keep the loads and multiplies busy. The order of the sums is fixed, so
/// results stay the same from run to run and for any thread count.
template <class Value, class Vector>
inline double sparseDot(const Value* value, const int* index, int begin, int end, const Vector& v) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int p = begin;
  for (; p + 4 <= end; p += 4) {
    s0 += value[p] * v[index[p]];
    s1 += value[p + 1] * v[index[p + 1]];
    s2 += value[p + 2] * v[index[p + 2]];
    s3 += value[p + 3] * v[index[p + 3]];
  }
  for (; p < end; ++p) s0 += value[p] * v[index[p]];
  return (s0 + s1) + (s2 + s3);
}

/// One row of a triangular sweep: rhs - the sum of value[p] * v[index[p]] over [begin, end). The row the
/// sweep solved just before (`last`, whose result `lastValue` is still in a register) is most often the
/// row's nearest neighbour in cell order: the last entry of a row's lower part going down, the first of
/// its upper part going up (`kUpward`). Its term is then taken from the register, after the others, so
/// that one multiply-add, not a load of what was just stored and a four-way reduction, lies on the chain
/// from row to row. With rows scaled by their diagonal (BlockSymmetricGaussSeidel.hpp) the 2D dam break's
/// preconditioner, 5,000 rows: 57 -> 38 us an application (it took 3.38 -> 3.23 ms of solve a step when
/// the term first went last).
template <bool kUpward, class Value, class Vector>
inline double sweepRow(const Value* value, const int* index, int begin, int end, double rhs, const Vector& v,
                       int last, double lastValue) {
  if (begin == end) return rhs;
  const int latest = kUpward ? begin : end - 1;
  if (index[latest] != last) return rhs - sparseDot(value, index, begin, end, v);
  const double others =
      kUpward ? sparseDot(value, index, begin + 1, end, v) : sparseDot(value, index, begin, end - 1, v);
  return (rhs - others) - value[latest] * lastValue;
}

/// Boundaries of `parts` contiguous ranges of nearly equal size over [0, n): parts + 1 values, at least
/// one range (at most n).
inline void splitRows(int n, int parts, std::vector<int>& start) {
  parts = std::max(1, std::min(parts, n));
  start.resize(static_cast<std::size_t>(parts) + 1);
  for (int b = 0; b <= parts; ++b)
    start[static_cast<std::size_t>(b)] = static_cast<int>(static_cast<long long>(n) * b / parts);
}

}  // namespace mpscave::sim
