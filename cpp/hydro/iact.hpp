// The pair interactions of the grad-h SPH equations, pkdgrav3's NewSPH (the
// forces of gravity/pp.h EvalSPHForces): the one source of these equations.
// Every loop over pairs is an instance of these templates on its lane type T
// (simd/lanes.hpp): the scalar reference, the lane loops (SSE2/AVX2) and the
// AVX-512 ones, in the per-particle and the symmetric force pass alike.
#pragma once
#include <type_traits>

#include "config.hpp"
#include "hydro/hydro.hpp"
#include "hydro/kernels.hpp"
#include "hydro/records.hpp"

namespace sph {

// Neighbour j's terms in particle i's density sums, from the kernel's w and
// dw/dq at r (zero outside the support); `in`: r^2 < H^2. d = x_i - x_j, dv = v_j - v_i,
// by component: arrays built inside an `omp simd` loop stay in memory, which
// keeps the loop from vectorising.
template <typename T, typename Mask>
inline DensitySums<T> density_pair(double dim, T m, T w, T dw, T r, Mask in, T iH, T dx, T dy, T dz, T dvx, T dvy,
                                   T dvz) {
  DensitySums<T> t;
  t.rho = m * w;
  t.drho = m * kernel_dH_term(dim, kernel_q(in, r, iH), w, dw);
  // m grad_i W / (C / H^(d+1)) = g d; nothing from i itself (r = 0).
  const T g = select(in && r > 0.0, m * dw / r, T(0.0));
  t.divv = g * (dvx * dx + dvy * dy + dvz * dz);
  t.curl[0] = g * (dvy * dz - dvz * dy);
  t.curl[1] = g * (dvz * dx - dvx * dz);
  t.curl[2] = g * (dvx * dy - dvy * dx);
  return t;
}

// The switches of the force equations, as the template flags F of force_pair:
// with them fixed, a lane loop has no branch left.
enum PairFlags { PAIR_BALSARA = 1, PAIR_ISENTROPIC = 2, PAIR_CONDUCTIVITY = 4, PAIR_OWN_SIGNAL = 8 };

struct PairSettings {
  double alpha, beta, conductivity;
  SignalVelocity signal;
  int flags;  // PairFlags
  explicit PairSettings(const Config& cfg)
      : alpha(cfg.alpha), beta(cfg.beta), conductivity(cfg.conductivity), signal(cfg.alpha, cfg.beta),
        flags((cfg.balsara ? PAIR_BALSARA : 0) | (cfg.isentropic ? PAIR_ISENTROPIC : 0) |
              (cfg.conductivity > 0 ? PAIR_CONDUCTIVITY : 0) | (cfg.pkdgrav_steps ? PAIR_OWN_SIGNAL : 0)) {}
};

// fn(std::integral_constant<int, F>) for the flags chosen at run time.
template <int F = 0, typename Fn>
inline decltype(auto) with_pair_flags(int flags, Fn&& fn) {
  if constexpr (F < 15) {
    if (flags != F) return with_pair_flags<F + 1>(flags, fn);
  }
  return fn(std::integral_constant<int, F>{});
}

// One pair's terms for its two particles.
template <typename T>
struct PairTerms {
  T coef_i;    // a_i += coef_i d (d = x_i - x_j)
  T du_i;      // du_i/dt: viscous heating, P dV when not isentropic, conductivity
  T signal_i;  // the pair's signal velocity for i's Courant condition
  T coef_j, du_j, signal_j;  // the same for j (BOTH), where a_j -= coef_j d
};

// The pair (i, j) at separation d = x_i - x_j, r = |d| > 0, with the flags F:
// i's terms, and j's too when BOTH. i and j are force records or PairSides
// (i's fields scalars, j's on the lane type T of d).
template <int KT, int F, bool BOTH, typename I, typename J, typename T>
inline PairTerms<T> force_pair(const I& i, const J& j, T dx, T dy, T dz, T r, const PairSettings& s) {
  // Kernel gradients of both supports; grad W = (dW/dr / r) d.
  const T ir = 1.0 / r;
  const T gi = select(r < i.H, i.gradC * kernel_dw<KT>(r * i.iH) * ir, T(0.0));
  const T gj = select(r < j.H, j.gradC * kernel_dw<KT>(r * j.iH) * ir, T(0.0));
  const T gbar = 0.5 * (gi + gj);
  const T vdotr = (i.v[0] - j.v[0]) * dx + (i.v[1] - j.v[1]) * dy + (i.v[2] - j.v[2]) * dz;
  // Monaghan viscosity with pkdgrav3's h-bar = (fBall_i + fBall_j) / 4 and eps = 0.01.
  const T hbar = 0.25 * (i.H + j.H);
  const T den = r * r + 0.01 * hbar * hbar;
  const T mu = select(vdotr < 0.0, hbar * vdotr / den, T(0.0));
  const T cbar = 0.5 * (i.c + j.c);
  const T rhobar = 0.5 * (i.rho + j.rho);
  T visc = (-s.alpha * cbar * mu + s.beta * mu * mu) / rhobar;
  if constexpr ((F & PAIR_BALSARA) != 0) visc = visc * (0.5 * (i.balsara + j.balsara));
  // Momentum: the same bracket from either side, every symmetric factor being
  // the same sum with its terms swapped.
  const T bracket = i.P_over_Omega_rho2 * gi + j.P_over_Omega_rho2 * gj + visc * gbar;
  T vsig = 0.0;
  if constexpr ((F & PAIR_CONDUCTIVITY) != 0) {
    // Price (2008) conductivity with v_sig = sqrt(|P_i - P_j| / rho_bar).
    const T dP = i.P - j.P;
    vsig = lane_sqrt(lane_max(dP, 0.0 - dP) / rhobar);
  }
  // Energy of the particle `self` paired with `other`: viscous heating, P dV when
  // not isentropic (its grad W pairs with the momentum equation's, so kinetic plus
  // thermal energy is conserved by the pair sum), conductivity.
  auto du_of = [&](auto m_other, auto pterm_self, T g_self, auto u_self, auto u_other) {
    T du = 0.5 * m_other * visc * vdotr * gbar;
    if constexpr ((F & PAIR_ISENTROPIC) == 0) du = du + m_other * pterm_self * vdotr * g_self;
    if constexpr ((F & PAIR_CONDUCTIVITY) != 0)
      du = du + m_other * s.conductivity * vsig * ((u_self - u_other) / rhobar) * (gbar * r);
    return du;
  };
  // pkdgrav3's own Courant signal (bSphPkdgravSteps) takes the particle's sound speed only.
  const T cmax = lane_max(T(i.c), T(j.c));
  // (Member by member: a zeroed aggregate is one block store, which keeps GCC
  // from vectorising the lane loops.)
  PairTerms<T> t;
  t.coef_i = (0.0 - j.m) * bracket;
  t.du_i = du_of(j.m, i.P_over_Omega_rho2, gi, i.u, j.u);
  t.signal_i = s.signal((F & PAIR_OWN_SIGNAL) != 0 ? T(i.c) : cmax, mu);
  if constexpr (BOTH) {  // as j's own loop has it: d and v_i - v_j change sign, d . v_ij does not
    t.coef_j = (0.0 - i.m) * bracket;
    t.du_j = du_of(i.m, j.P_over_Omega_rho2, gj, j.u, i.u);
    t.signal_j = s.signal((F & PAIR_OWN_SIGNAL) != 0 ? T(j.c) : cmax, mu);
  } else {
    t.coef_j = T(0.0);
    t.du_j = T(0.0);
    t.signal_j = T(0.0);
  }
  return t;
}

}  // namespace sph
