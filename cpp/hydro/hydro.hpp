// Per-particle hydrodynamics around the pair sums: what the density sums become
// (rho, Omega, div v, |curl v|, then u; P, c and the Balsara factor where read), the signal
// velocity, and the time-step criteria (Courant and acceleration), as pkdgrav3's
// NewSPH has them.
#pragma once
#include <cmath>
#include <limits>

#include "config.hpp"
#include "hydro/eos.hpp"
#include "particles.hpp"

namespace sph {

// pkdgrav3's signal velocity of a pair for the Courant condition,
// (1 + 0.6 alpha) c - 0.6 beta mu_ij (mu_ij <= 0: approaching pairs raise it);
// a particle alone has (1 + 0.6 alpha) c.
struct SignalVelocity {
  double c_factor, mu_factor;
  SignalVelocity(double alpha, double beta) : c_factor(1.0 + 0.6 * alpha), mu_factor(0.6 * beta) {}
  template <typename T>
  T operator()(T c, T mu) const { return c_factor * c - mu_factor * mu; }
  double alone(double c) const { return c_factor * c; }
};

// u of particle i from its predicted thermal variable, at the density of its
// last density pass.
inline void update_thermo(Particles& p, const IdealGas& eos, int64_t i) {
  p.u[i] = eos.u_from_thermal_f(p.thermal_pred[i], p.rho_gm1[i]);
}

// Pressure, sound speed and the Balsara factor of particle i, from its u and
// its last density pass: not stored (24 bytes a particle), taken where read.
struct ParticleThermo {
  double P, c, balsara;
};
inline ParticleThermo particle_thermo(const Particles& p, const IdealGas& eos, int64_t i) {
  ParticleThermo t;
  t.P = eos.pressure(p.rho[i], p.u[i]);
  t.c = eos.sound_speed(p.u[i]);
  // Balsara (1995) switch: ~1 in compression, ~0 in shear.
  const double adiv = std::fabs(p.divv[i]);
  t.balsara = adiv / (adiv + p.curlv[i] + 1e-4 * t.c / (0.5 * p.fball[i]) + 1e-300);
  return t;
}

// A particle's density sums over its neighbours, or one neighbour's terms of
// them (density_pair), in units of C/H^d (rho), -C/H^(d+1) (drho: d rho/dH)
// and C/H^(d+1) (divv and curl, before the division by rho Omega).
template <typename T = double>
struct DensitySums {
  T rho{}, drho{}, divv{}, curl[3]{};
};

// Particle i's rho, Omega, div v and |curl v| from its sums with support H
// (C = C_d / H^d), then u. too_large: H is held at its cap, where
// the kernel-number condition does not hold and Omega is taken as 1.
inline void finish_density(Particles& p, const IdealGas& eos, int64_t i, DensitySums<> s, double H, double C, int dim,
                           bool too_large) {
  const double iH = 1.0 / H;
  s.rho *= C;
  s.drho *= -C * iH;
  const double gC = C * iH;
  s.divv *= gC;
  for (double& c : s.curl) c *= gC;
  const double rho = s.rho, omega = too_large ? 1.0 : 1.0 + H / (dim * rho) * s.drho;
  p.rho[i] = rho;
  p.rho_gm1[i] = eos.rho_factor(rho);
  p.omega[i] = omega;
  p.divv[i] = s.divv / (rho * omega);
  p.curlv[i] = std::sqrt(s.curl[0] * s.curl[0] + s.curl[1] * s.curl[1] + s.curl[2] * s.curl[2]) / (rho * omega);
  update_thermo(p, eos, i);
}

// The time-step criteria of particle i from its force sums, pkdgrav3's, both
// with fBall/2: Courant eta_C (H/2) / max signal, acceleration eta sqrt((H/2) / |a|).
inline void set_criteria(Particles& p, const Config& cfg, int64_t i, double H, double max_signal) {
  constexpr double none = std::numeric_limits<double>::infinity();
  const double half = 0.5 * H;
  p.dt_courant[i] = max_signal > 0 ? cfg.eta_courant * half / max_signal : none;
  const double ax = p.acc(i, 0), ay = p.acc(i, 1), az = p.acc(i, 2);
  const double amag = std::sqrt(ax * ax + ay * ay + az * az);
  p.dt_accel[i] = amag > 0 ? cfg.eta_accel * std::sqrt(half / amag) : none;
}

// The criterion time step of particle i (infinity when every criterion is off).
inline double criterion_dt(const Particles& p, int64_t i, const Config& cfg) {
  double dt = std::numeric_limits<double>::infinity();
  if (cfg.courant_step) dt = std::min(dt, p.dt_courant[i]);
  if (cfg.accel_step) dt = std::min(dt, p.dt_accel[i]);
  return dt;
}

}  // namespace sph
