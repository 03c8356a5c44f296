// What the force pass's pair loops add up: one particle's running sums, one
// lane per neighbour slot, and the totals the symmetric pass adds each pair's
// other side to. The loops (passes/pairs_lanes.hpp, passes/pairs_avx512.hpp) share this face.
#pragma once
#include <cstdint>

#include "hydro/iact.hpp"
#include "hydro/records.hpp"

namespace sph {

// Running sums of one particle's force loop, one lane per neighbour slot.
struct LanePairSums {
  static constexpr int N = 8;
  double ax[N] = {}, ay[N] = {}, az[N] = {}, du[N] = {}, signal[N];
  int32_t rung[N] = {};
  int64_t count = 0;
  explicit LanePairSums(double self_signal) {
    for (int l = 0; l < N; ++l) signal[l] = self_signal;
  }
  // Lane sums and maxima in a fixed order (simd/lanes.hpp).
  static double sum(const double* v) { return sum8(v); }
  template <typename T>
  static T max(const T* v) { return max8(v); }
};

// A particle's totals over its pairs as a symmetric pass adds them up.
struct PairTotals {
  double a[3], du;  // acceleration, du/dt
  double signal;    // the largest pair signal (Courant)
  int32_t rung;     // the largest neighbour rung (limiter)
};

// Where a symmetric pass adds each pair's terms for its other particle j.
struct OtherSide {
  PairTotals* totals;
  int32_t rung_i;  // the rung of the particle whose pairs these are
};

// Particle a with its neighbours j[0..n) (n a multiple of 8), eight at a time,
// into `out`; with `other.totals`, each pair's terms for j added there too.
using PairSumsFn = void (*)(const ForceRecord& a, const ForceRecord* rec, const uint32_t* j, int64_t n,
                            const int32_t* rung, const double* box, const PairSettings& s, LanePairSums& out,
                            const OtherSide& other);

}  // namespace sph
