// The pair interaction of the grad-h SPH equations (pkdgrav3 gravity/pp.h
// EvalSPHForces), in one place, SWIFT-style: every loop that needs the
// physics of an i-j interaction calls this.
#pragma once
#include <cmath>
#include <cstdint>

#include "kernels.hpp"

namespace sph {

// What particle i or j brings to an interaction, packed in two cache lines so
// that a neighbour costs one record read, not one read per particle array.
struct alignas(64) ForceRecord {
  double x[3], v[3];  // position, predicted velocity
  double m, rho, H, iH, gradC;  // iH = 1/H, gradC = C_d / H^(d+1): dW/dr = gradC * dw/dq(r/H)
  double A;           // P / (Omega rho^2)
  double c, u, P, balsara;
};
static_assert(sizeof(ForceRecord) == 128, "a force record is two cache lines");

struct PairSettings {
  double alpha, beta, conductivity;
  bool balsara, isentropic;
  bool own_signal;  // pkdgrav3's Courant signal: the particle's own sound speed only
};

// A particle's totals over its pairs as a symmetric pass adds them up, in one
// cache line: each pair touches its other particle's line once.
struct alignas(64) PairTotals {
  double a[3], du;  // acceleration, du/dt
  double signal;    // the largest pair signal (Courant)
  int32_t rung;     // the largest neighbour rung (limiter)
};

struct PairResult {
  double acc_coef;   // a_i += acc_coef * d  (d = x_i - x_j)
  double du;         // du_i/dt contribution (heating, plus P dV when not isentropic)
  double signal;     // Courant denominator (1 + 0.6 alpha) c_i - 0.6 beta mu_ij
};

template <int KT>
inline PairResult interact(const ForceRecord& a, const ForceRecord& b, const double* d, double r,
                           const PairSettings& s) {
  // Kernel gradients of both supports; grad W = (dW/dr / r) d.
  const double ir = 1.0 / r;
  const double gi = r < a.H ? a.gradC * kernel_dw<KT>(r * a.iH) * ir : 0.0;
  const double gj = r < b.H ? b.gradC * kernel_dw<KT>(r * b.iH) * ir : 0.0;
  const double gbar = 0.5 * (gi + gj);
  const double vdotr = (a.v[0] - b.v[0]) * d[0] + (a.v[1] - b.v[1]) * d[1] + (a.v[2] - b.v[2]) * d[2];
  // Monaghan viscosity with pkdgrav3's h-bar = (fBall_i + fBall_j) / 4 and eps = 0.01.
  const double hbar = 0.25 * (a.H + b.H);
  const double mu = vdotr < 0 ? hbar * vdotr / (r * r + 0.01 * hbar * hbar) : 0.0;
  const double cbar = 0.5 * (a.c + b.c);
  const double rhobar = 0.5 * (a.rho + b.rho);
  double visc = (-s.alpha * cbar * mu + s.beta * mu * mu) / rhobar;
  if (s.balsara) visc *= 0.5 * (a.balsara + b.balsara);
  PairResult res;
  res.acc_coef = -b.m * (a.A * gi + b.A * gj + visc * gbar);
  // Energy: the pressure term with grad W^i pairs exactly with the momentum
  // equation, so (kinetic + thermal) is conserved by the pair sum.
  double du = 0.5 * b.m * visc * vdotr * gbar;
  if (!s.isentropic) du += b.m * a.A * vdotr * gi;
  if (s.conductivity > 0) {
    // Price (2008) conductivity with v_sig = sqrt(|P_i - P_j| / rho_bar).
    const double vsig = std::sqrt(std::fabs(a.P - b.P) / rhobar);
    du += b.m * s.conductivity * vsig * (a.u - b.u) / rhobar * (gbar * r);
  }
  res.du = du;
  res.signal = (1.0 + 0.6 * s.alpha) * (s.own_signal ? a.c : std::max(a.c, b.c)) - 0.6 * s.beta * mu;
  return res;
}

}  // namespace sph
