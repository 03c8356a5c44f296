// Ideal gas with the thermal variable pkdgrav3 evolves: the entropy function
// A = P / rho^gamma when bGasIsentropic is set, else the specific energy u.
#pragma once
#include <cmath>

namespace sph {

struct IdealGas {
  double gamma = 5.0 / 3.0;
  bool isentropic = true;

  // rho^(gamma - 1), the factor between A and u: the density pass keeps it per
  // particle, so the force pass and the kicks do not take the power again.
  double rho_factor(double rho) const { return isentropic ? std::pow(rho, gamma - 1.0) : 1.0; }
  // The thermal variable (A or u) of specific energy u at density rho.
  double thermal_from_u(double u, double rho) const {
    return isentropic ? u * (gamma - 1.0) / rho_factor(rho) : u;
  }
  // u from the thermal variable, rho^(gamma - 1) given.
  double u_from_thermal_f(double thermal, double rho_gm1) const {
    return isentropic ? thermal * rho_gm1 / (gamma - 1.0) : thermal;
  }
  // The thermal variable's rate from du/dt at fixed density (only heating changes A), rho^(gamma - 1) given.
  double dthermal_from_du_f(double du, double rho_gm1) const {
    return isentropic ? du * (gamma - 1.0) / rho_gm1 : du;
  }
  double pressure(double rho, double u) const { return (gamma - 1.0) * rho * u; }
  double sound_speed(double u) const { return std::sqrt(gamma * (gamma - 1.0) * u); }
};

}  // namespace sph
