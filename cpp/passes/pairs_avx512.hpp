// Eight pair interactions at once with AVX-512: force_pair (hydro/iact.hpp) on
// the lane type V8d, the eight neighbours gathered from their force records. The
// per-particle force pass uses this where the CPU has AVX-512 and Config::simd
// is set.
#pragma once
#include "simd/avx512.hpp"
#ifdef SPH_AVX512
#include <immintrin.h>

#include <cstdint>

#include "neighbours/cells.hpp"
#include "passes/pair_sums.hpp"

// GCC 12 warns inside its own intrinsics (the unset operand of _mm512_undefined_pd).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

namespace sph {

// Particle a with its neighbours j[0..n) (n a multiple of 8), eight at a time;
// lanes with r = 0 (a itself, padding, coincident particles) add nothing. The
// face of pair_sums_lanes without its symmetric side.
template <int KT, int F>
void pair_sums_avx512(const ForceRecord& a, const ForceRecord* rec, const uint32_t* j, int64_t n, const int32_t* rung,
                      const double* box, const PairSettings& s, LanePairSums& out, const OtherSide&) {
  constexpr bool need_u_P = (F & PAIR_CONDUCTIVITY) != 0, need_balsara = (F & PAIR_BALSARA) != 0;
  const double* ra = &a.x[0];
  const PairSide<double> i = side_of<double>([&](int k) { return ra[k]; }, need_u_P, need_balsara);
  const double* base = &rec[0].x[0];
  V8d ax(_mm512_loadu_pd(out.ax)), ay(_mm512_loadu_pd(out.ay)), az(_mm512_loadu_pd(out.az));
  V8d du(_mm512_loadu_pd(out.du)), signal(_mm512_loadu_pd(out.signal));
  __m256i rg = _mm256_loadu_si256((const __m256i*)out.rung);
  int64_t count = 0;
  for (int64_t c = 0; c < n; c += 8) {
    const __m256i idx = _mm256_loadu_si256((const __m256i*)(j + c));
    const __m256i off = _mm256_slli_epi32(idx, 4);  // ForceField::COUNT doubles a record
    // (The masked form with a zero pass-through: GCC 12 warns on the plain one's unset operand.)
    auto field = [&](int k) { return V8d(_mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xFF, off, base + k, 8)); };
    const PairSide<V8d> b = side_of<V8d>(field, need_u_P, need_balsara);
    const V8d dx = min_image(a.x[0] - field(ForceField::X), box[0]);
    const V8d dy = min_image(a.x[1] - field(ForceField::Y), box[1]);
    const V8d dz = min_image(a.x[2] - field(ForceField::Z), box[2]);
    const V8d r0 = lane_sqrt(dx * dx + dy * dy + dz * dz);
    const M8 pair = r0 > 0.0;
    const V8d r = select(pair, r0, V8d(1.0));  // finite where no pair, then dropped
    const PairTerms<V8d> t = force_pair<KT, F, false>(i, b, dx, dy, dz, r, s);
    ax = select(pair, ax + t.coef_i * dx, ax);
    ay = select(pair, ay + t.coef_i * dy, ay);
    az = select(pair, az + t.coef_i * dz, az);
    du = select(pair, du + t.du_i, du);
    signal = select(pair, lane_max(signal, t.signal_i), signal);
    const __m256i jr = _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), 0xFF, idx, rung, 4);
    rg = _mm256_mask_max_epi32(rg, pair.k, rg, jr);
    count += __builtin_popcount((unsigned)pair.k);
  }
  _mm512_storeu_pd(out.ax, ax.v); _mm512_storeu_pd(out.ay, ay.v); _mm512_storeu_pd(out.az, az.v);
  _mm512_storeu_pd(out.du, du.v); _mm512_storeu_pd(out.signal, signal.v);
  _mm256_storeu_si256((__m256i*)out.rung, rg);
  out.count += count;
}

}  // namespace sph

#pragma GCC diagnostic pop
#endif
