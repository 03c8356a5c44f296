// The scatter lists: for each active particle i, the j whose supports reach it
// while its own does not (H_i <= r_ij < H_j), the transpose of the density
// pass's gather lists, so that a particle's force loop sees every j with
// r < max(H_i, H_j).
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "config.hpp"
#include "neighbours/lists.hpp"
#include "particles.hpp"

namespace sph {

// Buffers build_scatter reuses.
struct ScatterScratch {
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> found;  // per thread: pairs (i, j), then (slot of i, j)
  std::vector<std::vector<int64_t>> offset;  // per thread: its pairs per slot, then where they go
  std::vector<int64_t> part;                 // pairs per thread's range of slots
};

// Builds nb.scatter for the active particles from the gather lists of density_list.
void build_scatter(const Particles& p, NeighbourLists& nb, const Config& cfg, ScatterScratch& scratch);

}  // namespace sph
