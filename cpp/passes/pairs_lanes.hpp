// Eight pair interactions at once as a loop over lanes that the compiler turns
// into vector code for the CPU it builds for (AVX2, or SSE2 without
// -march=native): force_pair (hydro/iact.hpp) on the lane type double. The
// force pass's Config::simd path where there is no AVX-512, and its symmetric
// pass everywhere.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#ifdef __AVX2__
#include <immintrin.h>
#endif

#include "neighbours/cells.hpp"
#include "passes/pair_sums.hpp"

namespace sph {

// Particle a with its neighbours j[0..n) (n a multiple of 8), eight at a time.
// Lanes with r = 0 (a itself, padding, coincident particles) add nothing.
// BOTH: also add each pair's terms for j to `other` (a symmetric pass), in lane
// order; j's terms are those j's own loop would give, bit for bit.
template <int KT, int F, bool BOTH>
void pair_sums_lanes(const ForceRecord& a, const ForceRecord* rec, const uint32_t* j, int64_t n, const int32_t* rung,
                     const double* box, const PairSettings& settings, LanePairSums& out, const OtherSide& other) {
  // A local copy, which every lane may read: read through the reference, the
  // settings are loaded only in lanes with a pair, a masked load of one address
  // that keeps the lane loop from vectorising.
  const PairSettings s = settings;
  constexpr int N = LanePairSums::N;
  constexpr bool need_u_P = (F & PAIR_CONDUCTIVITY) != 0, need_balsara = (F & PAIR_BALSARA) != 0;
  const double L0 = box[0], L1 = box[1], L2 = box[2];
  // Local copies, which the compiler keeps in registers (out could alias rec).
  double ax[N], ay[N], az[N], dus[N], sig[N];
  int32_t rg[N];
  for (int l = 0; l < N; ++l) {
    ax[l] = out.ax[l]; ay[l] = out.ay[l]; az[l] = out.az[l]; dus[l] = out.du[l];
    sig[l] = out.signal[l]; rg[l] = out.rung[l];
  }
  // i's fields as scalars; j's copied, a chunk of neighbours at a time, from
  // their records into one array per field, which the lane loop reads as
  // vectors (GCC does not gather from the 16-double records for AVX2).
  const double* ra = &a.x[0];
  const PairSide<double> i = side_of<double>([&](int k) { return ra[k]; }, need_u_P, need_balsara);
  const double xi = a.x[0], yi = a.x[1], zi = a.x[2];
  const int32_t rung_i = other.rung_i;
  constexpr int FIELDS = ForceField::COUNT, CHUNK = 64;
  alignas(32) double f[FIELDS][CHUNK];
  alignas(32) int32_t rj[CHUNK];
  // j's terms (BOTH); where no pair, 0 and -inf (signal), -1 (rung): no change.
  alignas(32) double ox[N], oy[N], oz[N], odu[N], osig[N];
  alignas(32) int32_t orung[N];
  int64_t count = 0;
  for (int64_t b0 = 0; b0 < n; b0 += CHUNK) {
    const int m = (int)std::min<int64_t>(CHUNK, n - b0);
#ifdef __AVX2__
    // Four records at a time, each quarter (four fields) of them transposed in
    // registers: a quarter of the loads and stores of a field-by-field copy.
    static_assert(FIELDS == 16 && CHUNK % 4 == 0, "records are four quarters of four doubles");
    for (int c = 0; c < m; c += 4) {  // m is a multiple of 8
      const double* r0 = &rec[j[b0 + c]].x[0];
      const double* r1 = &rec[j[b0 + c + 1]].x[0];
      const double* r2 = &rec[j[b0 + c + 2]].x[0];
      const double* r3 = &rec[j[b0 + c + 3]].x[0];
      for (int q = 0; q < FIELDS; q += 4) {
        const __m256d a = _mm256_load_pd(r0 + q), b = _mm256_load_pd(r1 + q);
        const __m256d e = _mm256_load_pd(r2 + q), g = _mm256_load_pd(r3 + q);
        const __m256d ab0 = _mm256_unpacklo_pd(a, b), ab1 = _mm256_unpackhi_pd(a, b);  // a0 b0 a2 b2, a1 b1 a3 b3
        const __m256d eg0 = _mm256_unpacklo_pd(e, g), eg1 = _mm256_unpackhi_pd(e, g);
        _mm256_store_pd(&f[q][c], _mm256_permute2f128_pd(ab0, eg0, 0x20));
        _mm256_store_pd(&f[q + 1][c], _mm256_permute2f128_pd(ab1, eg1, 0x20));
        _mm256_store_pd(&f[q + 2][c], _mm256_permute2f128_pd(ab0, eg0, 0x31));
        _mm256_store_pd(&f[q + 3][c], _mm256_permute2f128_pd(ab1, eg1, 0x31));
      }
      for (int l = 0; l < 4; ++l) rj[c + l] = rung[j[b0 + c + l]];
      if constexpr (BOTH)  // j's sums, read and written after the lane loop: fetched meanwhile
        for (int l = 0; l < 4; ++l) _mm_prefetch((const char*)(other.totals + j[b0 + c + l]), _MM_HINT_T0);
    }
#else
    for (int c = 0; c < m; ++c) {
      const double* rc = &rec[j[b0 + c]].x[0];
      for (int k = 0; k < FIELDS; ++k) f[k][c] = rc[k];
      rj[c] = rung[j[b0 + c]];
    }
#endif
    for (int c0 = 0; c0 < m; c0 += N) {
#pragma omp simd reduction(+ : count)
      for (int l = 0; l < N; ++l) {
        const int c = c0 + l;
        const double dx = min_image(xi - f[ForceField::X][c], L0);
        const double dy = min_image(yi - f[ForceField::Y][c], L1);
        const double dz = min_image(zi - f[ForceField::Z][c], L2);
        const double r0 = std::sqrt(dx * dx + dy * dy + dz * dz);
        const bool pair = r0 > 0.0;
        const double r = pair ? r0 : 1.0;  // finite where no pair, then dropped
        const PairSide<double> b = side_of<double>([&](int k) { return f[k][c]; }, need_u_P, need_balsara);
        const PairTerms<double> t = force_pair<KT, F, BOTH>(i, b, dx, dy, dz, r, s);
        ax[l] = pair ? ax[l] + t.coef_i * dx : ax[l];
        ay[l] = pair ? ay[l] + t.coef_i * dy : ay[l];
        az[l] = pair ? az[l] + t.coef_i * dz : az[l];
        dus[l] = pair ? dus[l] + t.du_i : dus[l];
        sig[l] = pair ? std::max(sig[l], t.signal_i) : sig[l];
        rg[l] = pair ? std::max(rg[l], rj[c]) : rg[l];
        count += pair;
        if constexpr (BOTH) {
          ox[l] = pair ? t.coef_j * dx : 0.0;  // j adds coef_j * (-d): subtracted below
          oy[l] = pair ? t.coef_j * dy : 0.0;
          oz[l] = pair ? t.coef_j * dz : 0.0;
          odu[l] = pair ? t.du_j : 0.0;
          osig[l] = pair ? t.signal_j : -std::numeric_limits<double>::infinity();
          orung[l] = pair ? rung_i : -1;
        }
      }
      if constexpr (BOTH) {
        for (int l = 0; l < N; ++l) {
          PairTotals& o = other.totals[j[b0 + c0 + l]];
          o.a[0] -= ox[l]; o.a[1] -= oy[l]; o.a[2] -= oz[l]; o.du += odu[l];
          o.signal = std::max(o.signal, osig[l]);
          o.rung = std::max(o.rung, orung[l]);
        }
      }
    }
  }
  for (int l = 0; l < N; ++l) {
    out.ax[l] = ax[l]; out.ay[l] = ay[l]; out.az[l] = az[l]; out.du[l] = dus[l];
    out.signal[l] = sig[l]; out.rung[l] = rg[l];
  }
  out.count += count;
}

}  // namespace sph
