// Eight pair interactions at once with AVX-512: the equations of interact()
// (sph_iact.hpp) on eight neighbours gathered from their force records. The
// force pass uses this where the CPU has AVX-512 and Config::simd is set; the
// scalar interact() stays the reference (tests compare the two).
#pragma once
#if defined(__AVX512F__) && defined(__AVX512VL__)
#define SPH_PAIRS_AVX512 1
#include <immintrin.h>

#include <algorithm>
#include <cstdint>

#include "kernels.hpp"
#include "simd/avx512.hpp"
#include "sph_iact.hpp"

// GCC 12 warns inside its own intrinsics (the unset operand of _mm512_undefined_pd).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

namespace sph {

// Running sums of one particle's force loop, one lane per neighbour slot.
struct PairLanes {
  __m512d ax = _mm512_setzero_pd(), ay = _mm512_setzero_pd(), az = _mm512_setzero_pd();
  __m512d du = _mm512_setzero_pd();
  __m512d signal;
  __m256i rung = _mm256_setzero_si256();
  int64_t count = 0;
  explicit PairLanes(double self_signal) : signal(_mm512_set1_pd(self_signal)) {}
};

// Minimum image along one axis, as separation() does it.
inline __m512d wrap8(__m512d d, double L) {
  const __m512d half = _mm512_set1_pd(0.5 * L), full = _mm512_set1_pd(L);
  const __mmask8 above = _mm512_cmp_pd_mask(d, half, _CMP_GT_OQ);
  const __mmask8 below = _mm512_cmp_pd_mask(d, _mm512_sub_pd(_mm512_setzero_pd(), half), _CMP_LT_OQ);
  d = _mm512_mask_sub_pd(d, above, d, full);
  return _mm512_mask_add_pd(d, below, d, full);
}

// Particle a with the eight neighbours j[0..7] (records at base + 16 j). Lanes
// with r = 0 (a itself, padding, coincident particles) add nothing.
template <int KT>
inline void interact8(const ForceRecord& a, const double* base, const uint32_t* j, const int32_t* rung,
                      const double* box, const PairSettings& s, PairLanes& acc) {
  static_assert(sizeof(ForceRecord) == 16 * sizeof(double), "records of 16 doubles");
  const __m256i idx = _mm256_loadu_si256((const __m256i*)j);
  const __m256i off = _mm256_slli_epi32(idx, 4);
  // (The masked form with a zero pass-through: GCC 12 warns on the plain one's unset operand.)
  auto field = [&](int f) { return _mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xFF, off, base + f, 8); };
  const __m512d bx = field(0), by = field(1), bz = field(2);
  const __m512d bv0 = field(3), bv1 = field(4), bv2 = field(5);
  const __m512d bm = field(6), brho = field(7), bH = field(8), biH = field(9), bgradC = field(10), bA = field(11);
  const __m512d bc = field(12);
  const __m512d dx = wrap8(_mm512_sub_pd(_mm512_set1_pd(a.x[0]), bx), box[0]);
  const __m512d dy = wrap8(_mm512_sub_pd(_mm512_set1_pd(a.x[1]), by), box[1]);
  const __m512d dz = wrap8(_mm512_sub_pd(_mm512_set1_pd(a.x[2]), bz), box[2]);
  const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
  const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd(), half = _mm512_set1_pd(0.5);
  const __m512d r0 = _mm512_sqrt_pd(r2);
  const __mmask8 pair = _mm512_cmp_pd_mask(r0, zero, _CMP_GT_OQ);
  const __m512d r = _mm512_mask_blend_pd(pair, one, r0);  // r = 1 where no pair: finite, then dropped
  const __m512d ir = _mm512_div_pd(one, r);
  // Kernel gradients of both supports.
  const __m512d aH = _mm512_set1_pd(a.H);
  const __m512d dwi = kernel_dw<KT>(V8d(_mm512_mul_pd(r, _mm512_set1_pd(a.iH)))).v;
  const __m512d gi = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(r, aH, _CMP_LT_OQ),
                                         _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(a.gradC), dwi), ir));
  const __m512d dwj = kernel_dw<KT>(V8d(_mm512_mul_pd(r, biH))).v;
  const __m512d gj = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(r, bH, _CMP_LT_OQ), _mm512_mul_pd(_mm512_mul_pd(bgradC, dwj), ir));
  const __m512d gbar = _mm512_mul_pd(half, _mm512_add_pd(gi, gj));
  const __m512d vdotr = _mm512_add_pd(
      _mm512_add_pd(_mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(a.v[0]), bv0), dx),
                    _mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(a.v[1]), bv1), dy)),
      _mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(a.v[2]), bv2), dz));
  // Monaghan viscosity with pkdgrav3's h-bar = (fBall_i + fBall_j) / 4 and eps = 0.01.
  const __m512d hbar = _mm512_mul_pd(_mm512_set1_pd(0.25), _mm512_add_pd(aH, bH));
  const __m512d den = _mm512_add_pd(_mm512_mul_pd(r, r), _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(0.01), hbar), hbar));
  const __m512d mu = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(vdotr, zero, _CMP_LT_OQ),
                                         _mm512_div_pd(_mm512_mul_pd(hbar, vdotr), den));
  const __m512d cbar = _mm512_mul_pd(half, _mm512_add_pd(_mm512_set1_pd(a.c), bc));
  const __m512d rhobar = _mm512_mul_pd(half, _mm512_add_pd(_mm512_set1_pd(a.rho), brho));
  __m512d visc = _mm512_div_pd(
      _mm512_add_pd(_mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(-s.alpha), cbar), mu),
                    _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(s.beta), mu), mu)),
      rhobar);
  if (s.balsara) visc = _mm512_mul_pd(visc, _mm512_mul_pd(half, _mm512_add_pd(_mm512_set1_pd(a.balsara), field(15))));
  const __m512d coef = _mm512_mul_pd(
      _mm512_sub_pd(zero, bm),
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_set1_pd(a.A), gi), _mm512_mul_pd(bA, gj)), _mm512_mul_pd(visc, gbar)));
  acc.ax = _mm512_mask_add_pd(acc.ax, pair, acc.ax, _mm512_mul_pd(coef, dx));
  acc.ay = _mm512_mask_add_pd(acc.ay, pair, acc.ay, _mm512_mul_pd(coef, dy));
  acc.az = _mm512_mask_add_pd(acc.az, pair, acc.az, _mm512_mul_pd(coef, dz));
  // Energy: viscous heating, P dV when not isentropic, conductivity.
  __m512d du = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(half, bm), visc), vdotr), gbar);
  if (!s.isentropic)
    du = _mm512_add_pd(du, _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(bm, _mm512_set1_pd(a.A)), vdotr), gi));
  if (s.conductivity > 0) {
    const __m512d dP = _mm512_sub_pd(_mm512_set1_pd(a.P), field(14));
    const __m512d absdP = _mm512_max_pd(dP, _mm512_sub_pd(zero, dP));
    const __m512d vsig = _mm512_sqrt_pd(_mm512_div_pd(absdP, rhobar));
    const __m512d du_u = _mm512_div_pd(_mm512_sub_pd(_mm512_set1_pd(a.u), field(13)), rhobar);
    du = _mm512_add_pd(du, _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(bm, _mm512_set1_pd(s.conductivity)), vsig), du_u),
                                         _mm512_mul_pd(gbar, r)));
  }
  acc.du = _mm512_mask_add_pd(acc.du, pair, acc.du, du);
  const __m512d csig = s.own_signal ? _mm512_set1_pd(a.c) : _mm512_max_pd(_mm512_set1_pd(a.c), bc);
  const __m512d signal = _mm512_sub_pd(_mm512_mul_pd(_mm512_set1_pd(1.0 + 0.6 * s.alpha), csig),
                                       _mm512_mul_pd(_mm512_set1_pd(0.6 * s.beta), mu));
  acc.signal = _mm512_mask_max_pd(acc.signal, pair, acc.signal, signal);
  const __m256i jr = _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), 0xFF, idx, rung, 4);
  acc.rung = _mm256_mask_max_epi32(acc.rung, pair, acc.rung, jr);
  acc.count += __builtin_popcount((unsigned)pair);
}

}  // namespace sph

#pragma GCC diagnostic pop
#endif
