// The neighbour lists of the current substep, kept apart from the particle
// state (a saved state does not copy them).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "parallel.hpp"
#include "particles.hpp"

namespace sph {

// gather(i) = every j with r_ij < H_i (self included), written by the density
// pass for the particles it solves; scatter holds, for active i, the j with
// H_i <= r_ij < H_j (CSR, sorted by j).
struct NeighbourLists {
  // The gather lists live in one arena per thread of the density pass, each
  // written in the order the thread solved its particles (cell blocks in Morton
  // order), so passes reading lists in particle order stream through memory; one
  // heap block per particle scattered them over the heap as the run went on.
  // A density pass starts the arenas afresh: the lists of particles it does not
  // solve are gone, and no pass reads them before the next one writes them.
  std::vector<ThreadVector<uint32_t>> arena;
  std::vector<int64_t> list_start;  // into arena[list_owner[i]]
  std::vector<uint32_t> list_size;
  std::vector<uint16_t> list_owner;
  bool gather_valid = false;  // every particle's gather list is current (a full density pass)

  struct Span {
    const uint32_t *b, *e;
    const uint32_t* begin() const { return b; }
    const uint32_t* end() const { return e; }
    size_t size() const { return (size_t)(e - b); }
  };
  Span gather(int64_t i) const {
    const uint32_t* a = arena[list_owner[i]].data() + list_start[i];
    return {a, a + list_size[i]};
  }
  // Entries of the active particles' lists outside density_list, per thread of
  // the density pass: a support that grew in its solve past the fBall
  // mark_density_needs searched with takes in particles that pass did not mark.
  // The force pass reads them too, so their records must be written as well.
  std::vector<ThreadVector<uint32_t>> unmarked;
  // Empty the arenas (and unmarked) for a density pass of `threads` threads (capacity kept).
  void start_lists(int threads);
  // scatter of the k-th active particle: scatter[scatter_start[k] .. scatter_start[k + 1]);
  // built by the force pass that sums each particle's own pairs, not by the symmetric one;
  // scatter_slot[i] = k for active i (other entries are stale; k < n < 2^32).
  std::vector<int64_t> scatter_start;
  std::vector<uint32_t> scatter_slot;
  std::vector<uint32_t> scatter;

  void resize(int64_t n);
  // Follow Particles::permute: lists move with their particles and are renumbered; scatter is cleared.
  void permute(const Permutation& perm);
};

}  // namespace sph
