// The particle set and the kick-drift-kick step loop over a base step dDelta
// split into rungs. Guards stop a run on NaN/Inf, non-positive density or
// energy, or a particle moving more than half a box in one substep, after
// restoring the state at the start of the base step.
#pragma once
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "config.hpp"
#include "hydro/eos.hpp"
#include "hydro/kernels.hpp"
#include "integrate/drift.hpp"
#include "neighbours/cells.hpp"
#include "neighbours/lists.hpp"
#include "particles.hpp"
#include "passes/forces.hpp"

namespace sph {

struct SimulationFault : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A step stopped between substeps because interrupted() said so; the state is the step's
// start if it was kept (keep_step_start), else mid-step.
struct StepInterrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Where a base step's time went (seconds), for profiles without a profiler.
enum Phase { PHASE_CELLS, PHASE_MARKING, PHASE_DENSITY, PHASE_FORCES, PHASE_INTEGRATE, PHASE_COUNT };
constexpr const char* PHASE_NAMES[PHASE_COUNT] = {"cells", "marking", "density", "forces", "integrate"};

// Sums over the particles for the step record and pkdgrav3's log columns.
struct Totals {
  double kinetic = 0, thermal = 0, momentum[3] = {0, 0, 0};
  double angular_momentum[3] = {0, 0, 0};  // sum m (r x v)
  double force[3] = {0, 0, 0};             // sum m a
  double virial = 0;                       // sum m (r . a)
};

struct StepStats {
  double time = 0, dt_min = 0, dt_max = 0;
  int substeps = 0;
  std::vector<int64_t> rung_histogram;
  int64_t density_interactions = 0, force_interactions = 0, particle_updates = 0;
  double phase_seconds[PHASE_COUNT] = {0, 0, 0, 0, 0};
  double seconds = 0;  // the whole step
  int threads = 1;     // OpenMP threads the step ran with
  bool pinned = false;  // each on a core of its own (thread_placement.hpp)
  Totals totals;       // at the end of the step
};

class Simulation {
 public:
  Simulation(const Vec3Array& pos, const Vec3Array& vel, const ScalarArray& mass, const ScalarArray& u,
             const Config& cfg, double time);

  // Density, smoothing length, P and c of every particle at the current state.
  void compute_density();
  // Density and forces of every particle at the current state (all active), as the
  // first substep of a step would compute them: for tests and diagnostics.
  void compute_forces();
  // Advance by one base step dDelta.
  StepStats step(double dDelta);
  // The particles a substep with these active ones (internal order) would solve
  // the density of: mark_density_needs on fresh cells, for tests. Leaves the
  // particles all active again.
  std::vector<uint8_t> marked_for(const std::vector<uint8_t>& active);
  // Replace u (internal order) at fixed density, e.g. to re-place particles on an isentrope.
  void set_u(const ScalarArray& u);
  void set_vel(const Vec3Array& vel);
  // Kinetic and thermal energy and momentum, summed in fixed chunks (the same
  // bits on any number of threads).
  Totals totals() const;
  // Continue from a checkpoint whose arrays were written into this object's
  // buffers (all of them, internal order): only the bookkeeping is restored here.
  void restore(double time, int64_t steps);

  Particles& particles() { return p_; }
  // Each particle's pressure, sound speed or Balsara factor (particle_thermo), in a fresh array.
  enum class Thermo { PRESSURE, SOUND, BALSARA };
  ScalarArray thermo(Thermo which) const;
  const Config& config() const { return cfg_; }
  const ForceBlocks& force_blocks() const { return force_scratch_.blocks; }  // the symmetric pass's last plan
  int64_t drift_walks() const { return drift_.walks; }  // lazy drifts replayed for a support grown past its batch
  double time() const { return time_; }
  int64_t steps_done() const { return steps_; }
  // Polled between substeps on the calling thread (a signal check): true stops the step.
  std::function<bool()> interrupted;
  int64_t density_interactions = 0, force_interactions = 0, particle_updates = 0;
  // Force passes that took the symmetric loop, those of them whose blocks had three
  // colours along some axis, and the particles their serial tails handled.
  int64_t symmetric_force_passes = 0, symmetric_three_colour_passes = 0, symmetric_tail_particles = 0;

 private:
  void rebuild_cells();
  void density_pass(const char* when, bool cells_current = false);
  void force_pass(const char* when);
  // The base step's phases (integrate/simulation.cpp).
  struct BaseStep;
  void begin_step(BaseStep& b);
  int64_t substep(BaseStep& b, int64_t T, bool first);
  // openers: the particles whose steps start now (null: all of them); the last
  // substep's active list, read before this one's replaces it.
  void open_and_drift(BaseStep& b, const std::vector<uint32_t>* openers, int64_t Tn, double dt);
  void check_drift(double dt);
  void mark_density_needs_of_active();
  void close_steps(BaseStep& b, int64_t Tn, bool base_end);
  void wake_neighbours(BaseStep& b, int64_t Tn);
  void stop_if_interrupted(const BaseStep& b);
  void check_substep_bound(const BaseStep& b);
  StepStats end_step(BaseStep& b);
  void restore_saved();  // back to the state at the start of the base step, if kept
  void require_step_end(const char* what) const;  // no step was left mid-way
  // vpred, thermal_pred, rho^(gamma-1) and u from the saved or checkpointed
  // arrays, at a synchronised point (the same bits as the passes that wrote them).
  void derive_thermo();
  void restore_and_throw(const std::string& msg);
  void sort_by_cell();
  void set_cell_width();  // 2 x the median fBall
  // Rungs from the time-step criteria, then the neighbour limiter, for a base step of dDelta.
  void start_rungs(double dDelta);
  // Apply a sort's permutation to the neighbour lists (deferred until they are read).
  void renumber_lists();
  [[noreturn]] void fault(int64_t i, const std::string& what);

  Config cfg_;
  Kernel kernel_;
  IdealGas eos_;
  Particles p_;
  SavedState saved_;  // the state at the start of the base step (guards restore it)
  bool saved_valid_ = false;  // saved_ is the start of the step running now
  bool in_step_ = false;      // a base step runs (from its saved start to its end)
  // A step stopped mid-way with its start not kept: the state is mid-step, and
  // only a checkpoint's restore makes it one a step can start from.
  int64_t left_mid_step_ = 0;  // that step's number (0: none)
  NeighbourLists nb_;
  ForceScratch force_scratch_;
  CellList cells_;
  Drift drift_;        // the drifts cells owe within a base step (empty between steps)
  CellSpeeds speeds_;  // per-cell velocity maxima: the skin and the half-box guard
  std::vector<int64_t> t_start_, t_end_;  // each particle's current step, in ticks of the base step
  double cell_width_ = 0;  // 2 x the median fBall at the last sort
  // The next step's starting rungs, found at the end of a step (while its lists
  // are current) for a next step of the same dDelta; cleared by any change of state.
  IntArray next_rung_;
  double next_rung_delta_ = 0;
  bool next_rung_ready_ = false;
  Permutation list_perm_;  // the last sort's permutation, not yet applied to nb_
  double time_ = 0, saved_time_ = 0;
  int64_t steps_ = 0;
  bool forces_ready_ = false, density_ready_ = false;
  bool thermal_ready_ = false;
  const char* phase_ = "";
  double phase_seconds_[PHASE_COUNT] = {0, 0, 0, 0, 0};  // accumulated over the run
};

}  // namespace sph
