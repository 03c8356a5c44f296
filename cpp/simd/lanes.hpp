// The lane types the physics templates (hydro/kernels.hpp, hydro/iact.hpp) are
// written for. A lane type T holds one value per lane: double (one pair, or one
// lane of a loop that `#pragma omp simd` turns into vector code), or V8d (eight
// pairs in an AVX-512 register: simd/avx512.hpp). Besides + - * / and < > with
// doubles mixed in (a double stands for the same value in every lane), a lane
// type has select(), lane_max() and lane_sqrt(). Each operation rounds as its
// double counterpart does, so every instance gives the bits of the scalar one.
#pragma once
#include <algorithm>
#include <cmath>

namespace sph {

// take ? a : b, lane by lane (the mask a comparison of the lane type gives).
inline double select(bool take, double a, double b) { return take ? a : b; }
inline double lane_max(double a, double b) { return std::max(a, b); }
inline double lane_sqrt(double a) { return std::sqrt(a); }

// The sum of eight lanes l[0..7] in a fixed order (lane 0 first): the same bits on every run.
inline double sum8(const double* l) { return ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7])); }
// The largest of eight lanes, lane 0 first.
template <typename T>
inline T max8(const T* l) {
  T m = l[0];
  for (int k = 1; k < 8; ++k) m = std::max(m, l[k]);
  return m;
}

}  // namespace sph
