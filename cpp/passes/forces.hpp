// Accelerations, the rate of the thermal variable and the per-particle time-step estimates for the
// active particles, over every neighbour with r < max(H_i, H_j): each particle
// its own pairs, from the density pass's gather lists plus their transpose
// (scatter); or, when every particle is active, each pair once for both
// particles, in coloured blocks of cells (neighbours/force_blocks.hpp).
#pragma once
#include <cstdint>
#include <vector>

#include "config.hpp"
#include "hydro/eos.hpp"
#include "hydro/timestep.hpp"
#include "hydro/kernels.hpp"
#include "neighbours/cells.hpp"
#include "neighbours/force_blocks.hpp"
#include "neighbours/lists.hpp"
#include "neighbours/scatter.hpp"
#include "particles.hpp"
#include "passes/pair_sums.hpp"

namespace sph {

struct ForceResult {
  int64_t interactions = 0;  // neighbour pairs evaluated
  int64_t updates = 0;       // active particles whose force was computed
  int64_t tail = -1;         // the symmetric pass: particles it handled on one thread (-1: not symmetric)
  int colours = 0;           // the symmetric pass: the colours of its blocks
};

// Buffers a force pass reuses: records of the particles it reads, and the
// largest neighbour rung of each active particle (for the limiter).
static_assert(TICK_BITS < 128, "a rung (at most TICK_BITS) fits max_nb_rung's bytes");
struct ForceScratch {
  std::vector<ForceRecord> records;
  std::vector<int8_t> max_nb_rung;
  ScatterScratch scatter;
  // The symmetric pass (every particle active): its blocks, the particles whose
  // supports are too large for them (handled after, on one thread, in index
  // order), and each particle's totals as the pairs come.
  ForceBlocks blocks;
  std::vector<uint32_t> tail;
  std::vector<PairTotals> totals;
};

// Fills acc, dthermal, dt_courant, dt_accel of active particles and scratch.max_nb_rung
// (reads only particles with needs_density set, the active ones and their neighbours,
// and those of nb.unmarked: the records of no others are current). `cells` lists
// the particles at their positions now (the symmetric pass walks its blocks).
ForceResult compute_forces(Particles& p, NeighbourLists& nb, const CellList& cells, const Kernel& K, const Config& cfg,
                           const IdealGas& eos, ForceScratch& scratch);

}  // namespace sph
