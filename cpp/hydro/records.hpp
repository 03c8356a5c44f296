// The packed particle record the force pass reads, and its lane form: what
// particle i or j brings to a pair, in two cache lines, so that a neighbour
// costs one record read rather than one read per particle array.
#pragma once
#include <cstddef>

#include "hydro/hydro.hpp"  // particle_thermo (and IdealGas)
#include "hydro/kernels.hpp"
#include "particles.hpp"

namespace sph {

struct alignas(64) ForceRecord {
  double x[3], v[3];            // position, predicted velocity
  double m, rho, H, iH, gradC;  // iH = 1/H, gradC = C_d / H^(d+1): dW/dr = gradC dw/dq(r/H)
  double P_over_Omega_rho2;     // the pressure term of the momentum equation
  double c, u, P, balsara;      // sound speed, specific energy, pressure, Balsara factor
};

// The fields by position, in doubles from the record's start, for the vector
// loops that read records as rows of 16 doubles (a gather, a transpose).
struct ForceField {
  enum : int { X, Y, Z, VX, VY, VZ, M, RHO, H, IH, GRADC, P_OVER_OMEGA_RHO2, C, U, P, BALSARA, COUNT };
};
constexpr bool force_fields_in_place() {
  constexpr size_t d = sizeof(double);
  return offsetof(ForceRecord, x) == ForceField::X * d && offsetof(ForceRecord, v) == ForceField::VX * d &&
         offsetof(ForceRecord, m) == ForceField::M * d && offsetof(ForceRecord, rho) == ForceField::RHO * d &&
         offsetof(ForceRecord, H) == ForceField::H * d && offsetof(ForceRecord, iH) == ForceField::IH * d &&
         offsetof(ForceRecord, gradC) == ForceField::GRADC * d &&
         offsetof(ForceRecord, P_over_Omega_rho2) == ForceField::P_OVER_OMEGA_RHO2 * d &&
         offsetof(ForceRecord, c) == ForceField::C * d && offsetof(ForceRecord, u) == ForceField::U * d &&
         offsetof(ForceRecord, P) == ForceField::P * d && offsetof(ForceRecord, balsara) == ForceField::BALSARA * d;
}
static_assert(force_fields_in_place(), "ForceField names the record's fields where they are");
static_assert(sizeof(ForceRecord) == ForceField::COUNT * sizeof(double) && sizeof(ForceRecord) == 128,
              "a force record is its 16 fields, two cache lines");

// What a particle brings to a pair on lane type T (simd/lanes.hpp): its force
// record but the position, one value per lane. The pair equations read sides of
// this type or force records alike (the same names).
template <typename T>
struct PairSide {
  T v[3];
  T m, rho, H, iH, gradC, P_over_Omega_rho2, c, u, P, balsara;
};

// The side whose fields field(ForceField::k) gives (one lane of per-field
// arrays, or eight gathered records); fields the equations will not read
// (need_u_P: conductivity; need_balsara) are left 0, so no load is spent on them.
template <typename T, typename Field>
inline PairSide<T> side_of(Field field, bool need_u_P, bool need_balsara) {
  PairSide<T> s;
  for (int k = 0; k < 3; ++k) s.v[k] = field(ForceField::VX + k);
  s.m = field(ForceField::M);
  s.rho = field(ForceField::RHO);
  s.H = field(ForceField::H);
  s.iH = field(ForceField::IH);
  s.gradC = field(ForceField::GRADC);
  s.P_over_Omega_rho2 = field(ForceField::P_OVER_OMEGA_RHO2);
  s.c = field(ForceField::C);
  s.u = need_u_P ? field(ForceField::U) : T(0.0);
  s.P = need_u_P ? field(ForceField::P) : T(0.0);
  s.balsara = need_balsara ? field(ForceField::BALSARA) : T(0.0);
  return s;
}

// Particle i's record.
inline ForceRecord force_record(const Particles& p, const Kernel& K, const IdealGas& eos, int64_t i) {
  const ParticleThermo t = particle_thermo(p, eos, i);
  ForceRecord r;
  for (int k = 0; k < 3; ++k) { r.x[k] = p.pos(i, k); r.v[k] = p.vpred(i, k); }
  r.m = p.mass[i];
  r.rho = p.rho[i];
  r.H = p.fball[i];
  r.iH = 1.0 / r.H;
  r.gradC = K.norm * K.inv_pow(r.H) * r.iH;
  r.P_over_Omega_rho2 = t.P / (p.omega[i] * p.rho[i] * p.rho[i]);
  r.c = t.c;
  r.u = p.u[i];
  r.P = t.P;
  r.balsara = t.balsara;
  return r;
}

}  // namespace sph
