// Density and smoothing length as pkdgrav3's NewSPH computes them: Newton
// iteration on the kernel-number condition V_d(H) sum_j W(r_ij, H) = nSmooth
// (self included), steps held within [0.5, 1.5] of the old H, a bisection
// fallback, the upper bound dBallSizeLimit, and the grad-h factor Omega.
#pragma once
#include <cstdint>
#include <string>

#include "config.hpp"
#include "hydro/eos.hpp"
#include "hydro/kernels.hpp"
#include "integrate/drift.hpp"
#include "neighbours/cells.hpp"
#include "neighbours/lists.hpp"
#include "particles.hpp"

namespace sph {

struct DensityResult {
  int64_t interactions = 0;  // pairs inside the final support, summed over particles
  int max_iterations = 0;
  int64_t failed = -1;       // a particle whose solve did not converge, or -1
  std::string failure;
};

// Solves H (fball), rho, Omega, div v, |curl v| for every particle with
// needs_density set, then P and c from the predicted thermal variable; their
// gather lists (every j with r_ij < H_i) go into nb, and into nb.unmarked the
// entries of active particles' lists without needs_density (a support grown past
// the one mark_density_needs searched with). With a drift, the cells the pass
// reads are first brought to the current time.
DensityResult compute_density(Particles& p, NeighbourLists& nb, const CellList& cells, const Kernel& K, const Config& cfg,
                              const IdealGas& eos, Drift* drift = nullptr);

// A first guess of H from the mean number density, for particles with fball <= 0.
void guess_fball(Particles& p, const Config& cfg);

}  // namespace sph
