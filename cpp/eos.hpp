// Ideal gas with the thermal variable pkdgrav3 evolves: the entropy function
// A = P / rho^gamma when bGasIsentropic is set, else the specific energy u.
#pragma once
#include <cmath>

namespace sph {

struct IdealGas {
  double gamma = 5.0 / 3.0;
  bool isentropic = true;

  double u_from_ent(double ent, double rho) const {
    return isentropic ? ent * std::pow(rho, gamma - 1.0) / (gamma - 1.0) : ent;
  }
  double ent_from_u(double u, double rho) const {
    return isentropic ? u * (gamma - 1.0) / std::pow(rho, gamma - 1.0) : u;
  }
  // d(ent)/dt from du/dt at fixed density (only heating changes A).
  double dent_from_du(double du, double rho) const {
    return isentropic ? du * (gamma - 1.0) / std::pow(rho, gamma - 1.0) : du;
  }
  double pressure(double rho, double u) const { return (gamma - 1.0) * rho * u; }
  double sound_speed(double u) const { return std::sqrt(gamma * (gamma - 1.0) * u); }
};

}  // namespace sph
