// Accelerations, d(ent)/dt and the per-particle time-step estimates for the
// active particles, over every neighbour with r < max(H_i, H_j): the density
// pass's gather lists plus their transpose (scatter).
#pragma once
#include <cstdint>

#include "cells.hpp"
#include "config.hpp"
#include "eos.hpp"
#include "kernels.hpp"
#include "particles.hpp"

namespace sph {

struct ForceResult {
  int64_t interactions = 0;  // neighbour pairs evaluated
  int64_t updates = 0;       // active particles whose force was computed
};

// Builds Particles::scatter for the active particles from the gather lists.
void build_scatter(Particles& p, const Config& cfg);

// Fills acc, dent, dt_courant, dt_accel of active particles; max_nb_rung gets
// the largest rung among each active particle's neighbours (for the limiter).
ForceResult compute_forces(Particles& p, const Kernel& K, const Config& cfg, const IdealGas& eos,
                           std::vector<int>& max_nb_rung);

}  // namespace sph
