// Eight pair interactions at once as a loop over lanes that the compiler turns
// into vector code for the CPU it builds for (AVX2, or SSE2 without
// -march=native): the force pass's Config::simd path where there is no AVX-512.
// The operations and their order are those of the AVX-512 interact8
// (pairs_avx512.hpp), so both give the same bits; the scalar interact()
// (sph_iact.hpp) stays the reference the tests compare with.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#ifdef __AVX2__
#include <immintrin.h>
#endif

#include "cells.hpp"
#include "kernels.hpp"
#include "sph_iact.hpp"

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

// Settings that change the pair equations, as template flags: with them fixed
// the lane loop has no branch left (a branch keeps the compiler from vectorising).
enum PairFlags { PAIR_BALSARA = 1, PAIR_ISENTROPIC = 2, PAIR_CONDUCTIVITY = 4, PAIR_OWN_SIGNAL = 8 };

inline int pair_flags(const PairSettings& s) {
  return (s.balsara ? PAIR_BALSARA : 0) | (s.isentropic ? PAIR_ISENTROPIC : 0) |
         (s.conductivity > 0 ? PAIR_CONDUCTIVITY : 0) | (s.own_signal ? PAIR_OWN_SIGNAL : 0);
}

// Where a symmetric pass adds each pair's terms for its other particle j.
struct OtherSide {
  PairTotals* totals;
  int32_t rung_i;  // the rung of the particle whose pairs these are
};

// Particle a with its neighbours j[0..n) (n a multiple of 8), eight at a time.
// Lanes with r = 0 (a itself, padding, coincident particles) add nothing.
// BOTH: also add each pair's terms for j to `other` (a symmetric pass), in lane
// order; j's terms are those j's own loop would give, bit for bit.
template <int KT, int F, bool BOTH>
void pair_sums_lanes(const ForceRecord& a, const ForceRecord* rec, const uint32_t* j, int64_t n, const int32_t* rung,
                     const double* box, const PairSettings& s, LanePairSums& out, const OtherSide& other) {
  constexpr int N = LanePairSums::N;
  const double L0 = box[0], L1 = box[1], L2 = box[2];
  const double alpha = s.alpha, beta = s.beta, conductivity = s.conductivity;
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
  const double xi = a.x[0], yi = a.x[1], zi = a.x[2], vxi = a.v[0], vyi = a.v[1], vzi = a.v[2];
  const double Hi = a.H, iHi = a.iH, gradCi = a.gradC, Ai = a.A, ci = a.c, rhoi = a.rho;
  const double balsarai = a.balsara, Pi = a.P, ui = a.u, mi = a.m;
  const int32_t rung_i = other.rung_i;
  enum { X, Y, Z, VX, VY, VZ, M, RHO, H, IH, GRADC, A, C, U, P, BALSARA, FIELDS };
  constexpr int CHUNK = 64;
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
        const double dx = min_image(xi - f[X][c], L0);
        const double dy = min_image(yi - f[Y][c], L1);
        const double dz = min_image(zi - f[Z][c], L2);
        const double r0 = std::sqrt(dx * dx + dy * dy + dz * dz);
        const bool pair = r0 > 0.0;
        const double r = pair ? r0 : 1.0;  // finite where no pair, then dropped
        const double ir = 1.0 / r;
        // Kernel gradients of both supports.
        const double dwi = kernel_dw<KT>(r * iHi);
        const double gi = r < Hi ? gradCi * dwi * ir : 0.0;
        const double dwj = kernel_dw<KT>(r * f[IH][c]);
        const double gj = r < f[H][c] ? f[GRADC][c] * dwj * ir : 0.0;
        const double gbar = 0.5 * (gi + gj);
        const double vdotr = (vxi - f[VX][c]) * dx + (vyi - f[VY][c]) * dy + (vzi - f[VZ][c]) * dz;
        // Monaghan viscosity with pkdgrav3's h-bar = (fBall_i + fBall_j) / 4 and eps = 0.01.
        const double hbar = 0.25 * (Hi + f[H][c]);
        const double den = r * r + 0.01 * hbar * hbar;
        const double mu = vdotr < 0.0 ? hbar * vdotr / den : 0.0;
        const double cbar = 0.5 * (ci + f[C][c]);
        const double rhobar = 0.5 * (rhoi + f[RHO][c]);
        double visc = (-alpha * cbar * mu + beta * mu * mu) / rhobar;
        if constexpr ((F & PAIR_BALSARA) != 0) visc = visc * (0.5 * (balsarai + f[BALSARA][c]));
        const double bracket = Ai * gi + f[A][c] * gj + visc * gbar;  // the same from j's side
        const double coef = (0.0 - f[M][c]) * bracket;
        ax[l] = pair ? ax[l] + coef * dx : ax[l];
        ay[l] = pair ? ay[l] + coef * dy : ay[l];
        az[l] = pair ? az[l] + coef * dz : az[l];
        // Energy: viscous heating, P dV when not isentropic, conductivity.
        double du = 0.5 * f[M][c] * visc * vdotr * gbar;
        if constexpr ((F & PAIR_ISENTROPIC) == 0) du = du + f[M][c] * Ai * vdotr * gi;
        double vsig = 0.0;
        if constexpr ((F & PAIR_CONDUCTIVITY) != 0) {
          const double dP = Pi - f[P][c];
          vsig = std::sqrt(std::max(dP, 0.0 - dP) / rhobar);
          const double du_u = (ui - f[U][c]) / rhobar;
          du = du + f[M][c] * conductivity * vsig * du_u * (gbar * r);
        }
        dus[l] = pair ? dus[l] + du : dus[l];
        const double csig = (F & PAIR_OWN_SIGNAL) != 0 ? ci : std::max(ci, f[C][c]);
        const double signal = (1.0 + 0.6 * alpha) * csig - 0.6 * beta * mu;
        sig[l] = pair ? std::max(sig[l], signal) : sig[l];
        rg[l] = pair ? std::max(rg[l], rj[c]) : rg[l];
        count += pair;
        if constexpr (BOTH) {
          // As j's own loop has it: d and v_i - v_j change sign (d . v_ij does not),
          // and every symmetric factor is the same sum with its terms swapped.
          const double coefj = (0.0 - mi) * bracket;
          ox[l] = pair ? coefj * dx : 0.0;  // j adds coefj * (-d): subtracted below
          oy[l] = pair ? coefj * dy : 0.0;
          oz[l] = pair ? coefj * dz : 0.0;
          double duj = 0.5 * mi * visc * vdotr * gbar;
          if constexpr ((F & PAIR_ISENTROPIC) == 0) duj = duj + mi * f[A][c] * vdotr * gj;
          if constexpr ((F & PAIR_CONDUCTIVITY) != 0)
            duj = duj + mi * conductivity * vsig * ((f[U][c] - ui) / rhobar) * (gbar * r);
          odu[l] = pair ? duj : 0.0;
          const double csigj = (F & PAIR_OWN_SIGNAL) != 0 ? f[C][c] : std::max(ci, f[C][c]);
          const double sigj = (1.0 + 0.6 * alpha) * csigj - 0.6 * beta * mu;
          osig[l] = pair ? sigj : -std::numeric_limits<double>::infinity();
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

template <int KT>
using PairSumsFn = void (*)(const ForceRecord&, const ForceRecord*, const uint32_t*, int64_t, const int32_t*,
                            const double*, const PairSettings&, LanePairSums&, const OtherSide&);

// The loop for these settings (BOTH: the symmetric pass's), chosen once per force pass.
template <int KT, bool BOTH>
PairSumsFn<KT> pair_sums_for(const PairSettings& s) {
  static constexpr PairSumsFn<KT> table[16] = {
      pair_sums_lanes<KT, 0, BOTH>,  pair_sums_lanes<KT, 1, BOTH>,  pair_sums_lanes<KT, 2, BOTH>,
      pair_sums_lanes<KT, 3, BOTH>,  pair_sums_lanes<KT, 4, BOTH>,  pair_sums_lanes<KT, 5, BOTH>,
      pair_sums_lanes<KT, 6, BOTH>,  pair_sums_lanes<KT, 7, BOTH>,  pair_sums_lanes<KT, 8, BOTH>,
      pair_sums_lanes<KT, 9, BOTH>,  pair_sums_lanes<KT, 10, BOTH>, pair_sums_lanes<KT, 11, BOTH>,
      pair_sums_lanes<KT, 12, BOTH>, pair_sums_lanes<KT, 13, BOTH>, pair_sums_lanes<KT, 14, BOTH>,
      pair_sums_lanes<KT, 15, BOTH>};
  return table[pair_flags(s)];
}

}  // namespace sph
