// The kick of kick-drift-kick: every change of a particle's velocity and thermal
// variable by its rates goes through here (a step's opening and closing half
// kicks, and the negative kick that shortens an opened step).
#pragma once
#include <cstdint>

#include "particles.hpp"

namespace sph {

// Particle i's velocity by acc dt, its thermal variable by its rate dt.
inline void kick(Particles& p, int64_t i, double dt) {
  p.vel.row(i) += p.acc.row(i) * dt;
  p.thermal[i] += p.dthermal[i] * dt;
}

}  // namespace sph
