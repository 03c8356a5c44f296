// Particle data in structure-of-arrays form. Row-major N x 3 blocks map onto
// numpy (N, 3) arrays without copies.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "parallel.hpp"

namespace sph {

using Vec3Array = Eigen::Array<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using ScalarArray = Eigen::ArrayXd;
using IntArray = Eigen::Array<int32_t, Eigen::Dynamic, 1>;
using IndexArray = Eigen::Array<int64_t, Eigen::Dynamic, 1>;
// A reordering of the particles, new[i] = old[perm[i]] (n < 2^32).
using Permutation = std::vector<uint32_t>;

struct Particles {
  Vec3Array pos, vel, acc;
  Vec3Array vpred;          // velocity predicted to the current time (for inactive particles)
  ScalarArray mass;
  // The thermal variable evolved: the entropy function A = P / rho^gamma when
  // isentropic, else u; its prediction to the current time, and its rate.
  ScalarArray thermal, thermal_pred, dthermal;
  ScalarArray u;             // specific internal energy at the current time
  // (Pressure, sound speed and the Balsara factor are functions of these, taken
  // where they are read: particle_thermo in hydro.hpp.)
  ScalarArray rho, fball, omega, divv, curlv;
  ScalarArray rho_gm1;       // rho^(gamma - 1) of the isentropic gas (1 otherwise), set with rho
  ScalarArray dt_courant, dt_accel;
  IntArray rung;
  IndexArray iorder;         // index of each particle in the input
  std::vector<uint8_t> active, needs_density;
  // The indices whose active / needs_density flag is set, increasing: a substep
  // with few active particles walks these, not every particle.
  std::vector<uint32_t> active_list, density_list;

  int64_t size() const { return mass.size(); }
  void set_all_active();
  void set_all_need_density();
  // active_list (and the count) from the active flags.
  void list_active();
  void resize(int64_t n);
  // Reorder every array by perm (new[i] = old[perm[i]]) through scratch_bytes of
  // memory the caller lends (dead during the permute); a buffer of its own for
  // this call if that is less than PERMUTE_SCRATCH_BYTES a particle.
  void permute(const Permutation& perm, void* scratch, size_t scratch_bytes);
  static constexpr size_t PERMUTE_SCRATCH_BYTES = 3 * sizeof(double);  // the widest row (pos, vel, ...)
  // active_list and density_list from the flags.
  void list_flags();
};

// What a base step returns to on a fault or a stop (kept only with
// Config::keep_step_start): the arrays the step writes and reads back. The rest
// are functions of these at the step's synchronised start (vpred = vel,
// thermal_pred = thermal; rho^(gamma-1) and u from rho and thermal), derived
// again by the caller, as a checkpoint's restore derives them; mass and iorder
// are not written within a step (only a sort between steps moves them), so they
// are not copied either: 150 bytes a particle, where a whole copy of the
// particles is 222.
struct SavedState {
  Vec3Array pos, vel, acc;
  ScalarArray thermal, dthermal, rho, fball, omega, divv, curlv, dt_courant, dt_accel;
  IntArray rung;
  std::vector<uint8_t> active, needs_density;

  int64_t size() const { return rho.size(); }
  // Copied by all threads (every base step saves).
  void save(const Particles& p);
  // Back into p's own buffers (the same size: numpy views stay valid), its lists from the flags.
  // p's mass and iorder must be the saved start's: no sort since the save.
  void restore(Particles& p) const;
};

}  // namespace sph
