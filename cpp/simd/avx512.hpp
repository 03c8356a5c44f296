// V8d, the AVX-512 lane type: eight doubles in a register, with the operations
// of simd/lanes.hpp, so that the physics templates instantiate for eight pairs at
// once. Each operator is the one instruction of its double counterpart (no fused
// multiply-adds), so the lanes hold the scalar bits.
#pragma once
#if defined(__AVX512F__) && defined(__AVX512VL__)
#define SPH_AVX512 1
#include <immintrin.h>

#include <algorithm>
#include <cstdint>

#include "simd/lanes.hpp"

namespace sph {

struct V8d {
  __m512d v;
  V8d() = default;
  V8d(double x) : v(_mm512_set1_pd(x)) {}  // the same value in every lane (implicit: doubles mix in)
  explicit V8d(__m512d x) : v(x) {}
};
struct M8 {  // a lane mask, as comparisons give it
  __mmask8 k;
};

inline V8d operator+(V8d a, V8d b) { return V8d(_mm512_add_pd(a.v, b.v)); }
inline V8d operator-(V8d a, V8d b) { return V8d(_mm512_sub_pd(a.v, b.v)); }
inline V8d operator*(V8d a, V8d b) { return V8d(_mm512_mul_pd(a.v, b.v)); }
inline V8d operator/(V8d a, V8d b) { return V8d(_mm512_div_pd(a.v, b.v)); }
inline M8 operator<(V8d a, V8d b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ)}; }
inline M8 operator>(V8d a, V8d b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ)}; }
inline V8d select(M8 take, V8d a, V8d b) { return V8d(_mm512_mask_blend_pd(take.k, b.v, a.v)); }
inline V8d lane_max(V8d a, V8d b) { return V8d(_mm512_max_pd(a.v, b.v)); }
inline V8d lane_sqrt(V8d a) { return V8d(_mm512_sqrt_pd(a.v)); }

// Lane sums and maxima in simd/lanes.hpp's fixed order.
inline double sum8(V8d v) {
  alignas(64) double l[8];
  _mm512_store_pd(l, v.v);
  return sum8(l);
}
inline double max8(V8d v) {
  alignas(64) double l[8];
  _mm512_store_pd(l, v.v);
  return max8(l);
}
inline int32_t max8(__m256i v) {
  alignas(32) int32_t l[8];
  _mm256_store_si256((__m256i*)l, v);
  return max8(l);
}

}  // namespace sph

#endif
