// Particle data in structure-of-arrays form. Row-major N x 3 blocks map onto
// numpy (N, 3) arrays without copies.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "config.hpp"

namespace sph {

using Vec3Array = Eigen::Array<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using ScalarArray = Eigen::ArrayXd;
using IntArray = Eigen::Array<int32_t, Eigen::Dynamic, 1>;
using IndexArray = Eigen::Array<int64_t, Eigen::Dynamic, 1>;

struct Particles {
  Vec3Array pos, vel, acc;
  Vec3Array vpred;          // velocity predicted to the current time (for inactive particles)
  ScalarArray mass;
  ScalarArray ent, entpred;  // thermal variable: A (isentropic) or u, and its prediction
  ScalarArray dent;          // d(ent)/dt
  ScalarArray u;             // specific internal energy at the current time
  ScalarArray rho, fball, omega, pressure, sound, divv, curlv, balsara;
  ScalarArray rho_gm1;       // rho^(gamma - 1) of the isentropic gas (1 otherwise), set with rho
  ScalarArray dt_courant, dt_accel;
  IntArray rung;
  IndexArray iorder;         // index of each particle in the input
  std::vector<uint8_t> active, needs_density, too_large;
  // The indices whose active / needs_density flag is set, increasing: a substep
  // with few active particles walks these, not every particle.
  std::vector<uint32_t> active_list, density_list;

  int64_t size() const { return mass.size(); }
  void set_all_active();
  void set_all_need_density();
  // active_list (and the count) from the active flags.
  void list_active();
  void resize(int64_t n);
  // Reorder every array by perm (new[i] = old[perm[i]]).
  void permute(const std::vector<int64_t>& perm);
  // active_list and density_list from the flags.
  void list_flags();
};

// What a base step returns to on a fault or a stop: the arrays the step reads
// before it writes them. The rest are functions of these at the step's
// synchronised start (vpred = vel, entpred = ent; rho^(gamma-1), u, P, c and the
// Balsara factor from rho and ent), derived again by the caller, as a
// checkpoint's restore derives them: 175 bytes a particle, where a whole copy
// of the particles was 255.
struct SavedState {
  Vec3Array pos, vel, acc;
  ScalarArray mass, ent, dent, rho, fball, omega, divv, curlv, dt_courant, dt_accel;
  IntArray rung;
  IndexArray iorder;
  std::vector<uint8_t> active, needs_density, too_large;

  int64_t size() const { return mass.size(); }
  // Copied by all threads (one thread's memcpy of every array was 85 ms of a 128^3 step).
  void save(const Particles& p);
  // Back into p's own buffers (the same size: numpy views stay valid), its lists from the flags.
  void restore(Particles& p) const;
};

// Neighbour lists of the current substep, kept apart from the particle state
// (a saved state does not copy them). gather(i) = every j with r_ij < H_i (self
// included), written by the density pass for the particles it solves; scatter
// holds, for active i, the j with H_i <= r_ij < H_j (CSR, sorted by j).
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
  // scatter_slot[i] = k for active i (other entries are stale).
  std::vector<int64_t> scatter_start;
  std::vector<int64_t> scatter_slot;
  std::vector<uint32_t> scatter;

  void resize(int64_t n);
  // Follow Particles::permute: lists move with their particles and are renumbered; scatter is cleared.
  void permute(const std::vector<int64_t>& perm);
};

}  // namespace sph
