#include "integrate/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "hydro/hydro.hpp"
#include "hydro/timestep.hpp"
#include "integrate/kick.hpp"
#include "integrate/step_ends.hpp"
#include "neighbours/walk.hpp"
#include "parallel.hpp"
#include "passes/density.hpp"
#include "passes/forces.hpp"
#include "passes/marking.hpp"
#include "thread_placement.hpp"

namespace sph {

namespace {

bool finite3(const Vec3Array& a, int64_t i) {
  return std::isfinite(a(i, 0)) && std::isfinite(a(i, 1)) && std::isfinite(a(i, 2));
}

std::string fmt(double x) {
  std::ostringstream os;
  os.precision(6);
  os << x;
  return os.str();
}

const char* AXIS[3] = {"x", "y", "z"};

// The smallest i < n with bad(i), or -1: guards scan in parallel and still
// report the same particle on any number of threads.
template <typename Pred>
int64_t first_where(int64_t n, Pred bad) {
  int64_t first = n;
#pragma omp parallel for schedule(static) reduction(min : first) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i)
    if (i < first && bad(i)) first = i;
  return first < n ? first : -1;
}

// Adds the seconds of its scope to a phase counter.
struct PhaseTimer {
  double& total;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  explicit PhaseTimer(double& t) : total(t) {}
  ~PhaseTimer() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

}  // namespace

Simulation::Simulation(const Vec3Array& pos, const Vec3Array& vel, const ScalarArray& mass, const ScalarArray& u,
                       const Config& cfg, double time)
    : cfg_(cfg), kernel_(cfg.kernel, cfg.dim), time_(time) {
  if (cfg.n_smooth <= 0) throw std::invalid_argument("nSmooth must be positive");
  if (!(cfg.gamma > 1.0)) throw std::invalid_argument("dConstGamma must be > 1");
  for (int k = 0; k < cfg.dim; ++k)
    if (!(cfg.box[k] > 0)) throw std::invalid_argument("box lengths must be positive");
  const int64_t n = mass.size();
  if (n == 0) throw std::invalid_argument("no particles");
  if (n >= (int64_t(1) << 32)) throw std::invalid_argument("more than 2^32 - 1 particles");
  if (pos.rows() != n || vel.rows() != n || u.size() != n)
    throw std::invalid_argument("pos, vel, mass and u must have the same length");
  use_threads(cfg.threads);
  eos_.gamma = cfg.gamma;
  eos_.isentropic = cfg.isentropic;
  p_.resize(n);
  nb_.resize(n);
  p_.pos = pos;
  p_.vel = vel;
  for (int k = cfg.dim; k < 3; ++k) { p_.pos.col(k).setZero(); p_.vel.col(k).setZero(); }
  p_.vpred = p_.vel;
  p_.mass = mass;
  p_.u = u;
  p_.thermal = u;  // a temperature-derived u; converted to A once the density is known
  p_.thermal_pred = u;
  for (int64_t i = 0; i < n; ++i) {
    if (!finite3(p_.pos, i) || !finite3(p_.vel, i) || !std::isfinite(mass[i]) || !std::isfinite(u[i]))
      throw std::invalid_argument("particle " + std::to_string(i) + " has a NaN or Inf in its input");
    if (!(mass[i] > 0)) throw std::invalid_argument("particle " + std::to_string(i) + " has mass <= 0");
    if (!(u[i] > 0)) throw std::invalid_argument("particle " + std::to_string(i) + " has internal energy <= 0");
    for (int k = 0; k < cfg.dim; ++k) {  // wrap into [-L/2, L/2) as pkdgrav3 does on output
      double& x = p_.pos(i, k);
      x -= cfg.box[k] * std::floor(x / cfg.box[k] + 0.5);
    }
  }
  guess_fball(p_, cfg_);
  sort_by_cell();
}

// Cells twice the median fBall at the last sort: a typical first search (1.1
// fBall) plus the skin stays within the 27 cells around its own, where cells
// only as wide as that search walked 125 as soon as the skin grew (the history
// of this choice: benchmarks/HISTORY.md).
// Positions are wrapped into the box here only: between builds particles drift
// unwrapped, so each keeps the periodic image of the cell it is listed in.
void Simulation::rebuild_cells() {
  drift_.catch_up_all(p_, cells_);  // every particle is read (integration's time, not the cells')
  PhaseTimer timer(phase_seconds_[PHASE_CELLS]);
  const int64_t n = p_.size();
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i)
    for (int k = 0; k < cfg_.dim; ++k) {
      double& x = p_.pos(i, k);
      x -= cfg_.box[k] * std::floor(x / cfg_.box[k] + 0.5);
    }
  cells_.build(p_.pos, cfg_.dim, cfg_.box, cell_width_);
  drift_.rebuilt(cells_);
  speeds_.invalidate(cells_);
  // Drift up to a quarter cell (by default) before the next build: searches walk
  // a little further, and substeps with few active particles skip the build.
  cells_.skin_max = cfg_.cell_skin * cell_width_;
}

void Simulation::renumber_lists() {
  if (list_perm_.empty()) return;
  nb_.permute(list_perm_);
  list_perm_.clear();
}

void Simulation::start_rungs(double dDelta) {
  const int64_t n = p_.size();
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) p_.rung[i] = rung_from_dt(criterion_dt(p_, i, cfg_), dDelta, cfg_);
  if (cfg_.rung_limiter) limit_rungs(p_, nb_, cells_, cfg_);
}

namespace {
// The k-th smallest of the m values v(j), as std::nth_element finds it, with the
// threads sharing the work: counts in buckets over [min, max] (a monotone map, so
// a bucket's values lie between its neighbours') find the bucket that holds it,
// and only that bucket's values are selected from, so that no thread waits on
// one thread's selection.
template <typename Value>
double kth_smallest(int64_t m, int64_t k, Value v) {
  auto serial = [&] {
    std::vector<double> h(m);
    for (int64_t j = 0; j < m; ++j) h[j] = v(j);
    std::nth_element(h.begin(), h.begin() + k, h.end());
    return h[k];
  };
  if (m <= PARALLEL_MIN) return serial();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool finite = true;
#pragma omp parallel for schedule(static) reduction(min : lo) reduction(max : hi) reduction(&& : finite)
  for (int64_t j = 0; j < m; ++j) {
    const double x = v(j);
    finite = finite && std::isfinite(x);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  if (!finite) return serial();  // (the order std::nth_element gives NaN)
  if (!(hi > lo)) return lo;
  constexpr int B = 4096;
  const double scale = B / (hi - lo);
  auto bucket = [&](int64_t j) { return std::min(B - 1, (int)((v(j) - lo) * scale)); };
  const std::vector<int64_t> count = histogram(m, B, bucket);
  int b = 0;
  while (k >= count[b]) k -= count[b++];
  std::vector<uint32_t> in_bucket;
  indices_where(m, in_bucket, [&](int64_t j) { return bucket(j) == b; });
  std::vector<double> in(in_bucket.size());
  for (size_t q = 0; q < in.size(); ++q) in[q] = v(in_bucket[q]);
  std::nth_element(in.begin(), in.begin() + k, in.end());
  return in[k];
}
}  // namespace

void Simulation::set_cell_width() {
  // The width follows the supports once a base step (a substep's rebuild keeps it):
  // the median of every 8th particle's (of all of them for small runs) is near
  // enough, at an eighth of the selection's work.
  const int64_t n = p_.size(), stride = n > 65536 ? 8 : 1, m = (n + stride - 1) / stride;
  cell_width_ = 2.0 * kth_smallest(m, m / 2, [&](int64_t j) { return p_.fball[j * stride]; });
}

void Simulation::sort_by_cell() {
  set_cell_width();
  // A step ends with a full substep that rebuilt the cells, and nothing has moved
  // since (no drift: skin 0): unless the new width changes the grid, the same
  // cells would be built again.
  int grid[3];
  CellList::grid(cfg_.dim, cfg_.box, cell_width_, grid);
  const bool same = (int64_t)cells_.cell_of.size() == p_.size() && cells_.skin == 0.0 &&
                    grid[0] == cells_.ncell[0] && grid[1] == cells_.ncell[1] && grid[2] == cells_.ncell[2];
  if (same) cells_.skin_max = cfg_.cell_skin * cell_width_;
  else rebuild_cells();
  PhaseTimer timer(phase_seconds_[PHASE_CELLS]);
  // Reorder only once enough particles have left the Morton order (each that
  // moved to another cell breaks it at most twice): reordering copies every
  // array, while a few strays cost little locality.
  // The order is part of the checkpointed state, so a restart continues it.
  if (cells_.order_breaks() * 64 <= p_.size()) return;
  Permutation perm = cells_.order();
  // The force records are dead between force passes (each pass writes every
  // record it reads, and a permute would leave them in the old order anyway):
  // their buffer is the permute's scratch.
  std::vector<ForceRecord>& lent = force_scratch_.records;
  p_.permute(perm, lent.data(), lent.size() * sizeof(ForceRecord));
  if (next_rung_ready_) {
    const IntArray r = next_rung_;
    for (int64_t i = 0; i < (int64_t)perm.size(); ++i) next_rung_[i] = r[perm[i]];
  }
  // The lists are renumbered only if read before the next density pass rewrites
  // them (after set_u, or a step of another dDelta): a normal next step never does.
  cells_.renumber_sorted();
  if (nb_.gather_valid) list_perm_ = std::move(perm);
}

Totals Simulation::totals() const {
  const int64_t n = p_.size(), chunk = 4096, nchunks = (n + chunk - 1) / chunk;
  std::vector<Totals> part(nchunks);
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t b = 0; b < nchunks; ++b) {
    Totals& t = part[b];
    for (int64_t i = b * chunk; i < std::min(n, (b + 1) * chunk); ++i) {
      const double m = p_.mass[i];
      const double vx = p_.vel(i, 0), vy = p_.vel(i, 1), vz = p_.vel(i, 2);
      const double x = p_.pos(i, 0), y = p_.pos(i, 1), z = p_.pos(i, 2);
      const double ax = p_.acc(i, 0), ay = p_.acc(i, 1), az = p_.acc(i, 2);
      t.kinetic += 0.5 * m * (vx * vx + vy * vy + vz * vz);
      t.thermal += m * p_.u[i];
      t.momentum[0] += m * vx; t.momentum[1] += m * vy; t.momentum[2] += m * vz;
      t.angular_momentum[0] += m * (y * vz - z * vy);
      t.angular_momentum[1] += m * (z * vx - x * vz);
      t.angular_momentum[2] += m * (x * vy - y * vx);
      t.force[0] += m * ax; t.force[1] += m * ay; t.force[2] += m * az;
      t.virial += m * (x * ax + y * ay + z * az);
    }
  }
  Totals sum;
  for (const Totals& t : part) {
    sum.kinetic += t.kinetic;
    sum.thermal += t.thermal;
    sum.virial += t.virial;
    for (int k = 0; k < 3; ++k) {
      sum.momentum[k] += t.momentum[k];
      sum.angular_momentum[k] += t.angular_momentum[k];
      sum.force[k] += t.force[k];
    }
  }
  return sum;
}

[[noreturn]] void Simulation::fault(int64_t i, const std::string& what) {
  std::ostringstream os;
  os << "step " << steps_ + 1 << " (t = " << fmt(time_) << ", " << phase_ << "): particle "
     << p_.iorder[i] << ": " << what;
  restore_and_throw(os.str());
  throw SimulationFault(os.str());  // not reached
}

void Simulation::restore_and_throw(const std::string& msg) {
  restore_saved();
  throw SimulationFault(msg);
}

void Simulation::restore_saved() {
  if (in_step_ && !saved_valid_) left_mid_step_ = steps_ + 1;  // its start was not kept
  in_step_ = false;
  if (saved_valid_ && saved_.size() == p_.size()) {
    saved_.restore(p_);
    derive_thermo();
    drift_.clear();  // the start of the step: nothing owed
    time_ = saved_time_;
    next_rung_ready_ = false;
    list_perm_.clear();
    nb_.gather_valid = false;  // lists are not saved: the restored positions need new ones
    rebuild_cells();
  }
  saved_valid_ = false;  // the state is the saved one now; the step that runs from it saves it again
}

void Simulation::density_pass(const char* when, bool cells_current) {
  phase_ = when;
  list_perm_.clear();  // the lists it writes are in the current order; the rest are stale
  if (!cells_current) rebuild_cells();
  DensityResult res;
  {
    PhaseTimer timer(phase_seconds_[PHASE_DENSITY]);
    res = sph::compute_density(p_, nb_, cells_, kernel_, cfg_, eos_, &drift_);
  }
  nb_.gather_valid = (int64_t)p_.density_list.size() == p_.size();
  {
    // Supports changed: the cells' reach follows them in place for a few, or is
    // recomputed when next needed for many.
    PhaseTimer timer(phase_seconds_[PHASE_CELLS]);
    if (8 * p_.density_list.size() < (size_t)p_.size()) cells_.grow_hmax(p_.fball, p_.density_list);
    else cells_.reach_valid = false;
  }
  density_interactions += res.interactions;
  if (res.failed >= 0) fault(res.failed, res.failure);
  auto bad_rho = [&](int64_t i) { return !(p_.rho[i] > 0) || !std::isfinite(p_.rho[i]); };
  auto bad_omega = [&](int64_t i) { return !std::isfinite(p_.omega[i]) || !(p_.omega[i] > 0); };
  const std::vector<uint32_t>& list = p_.density_list;
  const int64_t q = first_where((int64_t)list.size(), [&](int64_t q) { return bad_rho(list[q]) || bad_omega(list[q]); });
  const int64_t i = q < 0 ? -1 : (int64_t)list[q];
  if (i >= 0 && bad_rho(i)) fault(i, "density " + fmt(p_.rho[i]) + " is not positive and finite");
  if (i >= 0) fault(i, "grad-h factor Omega " + fmt(p_.omega[i]) + " is not positive and finite");
}

void Simulation::require_step_end(const char* what) const {
  if (left_mid_step_ == 0) return;
  throw SimulationFault(std::string(what) + ": step " + std::to_string(left_mid_step_) +
                        " stopped mid-way and its start was not kept (bSphKeepStepStart off), so the "
                        "state is mid-step; expected a new engine, or one restored from a checkpoint");
}

void Simulation::compute_density() {
  require_step_end("compute_density");
  next_rung_ready_ = false;  // lists (and, with the forces, the criteria) change
  p_.set_all_need_density();
  const bool first = !thermal_ready_;
  const ScalarArray u_in = p_.u;  // the density pass overwrites u from the (not yet converted) thermal
  density_pass(first ? "initial density" : "density");
  if (first) {  // the input u becomes A (or stays u) at the density just found
    for (int64_t i = 0; i < p_.size(); ++i) {
      p_.thermal[i] = eos_.thermal_from_u(u_in[i], p_.rho[i]);
      p_.thermal_pred[i] = p_.thermal[i];
      update_thermo(p_, eos_, i);
    }
    thermal_ready_ = true;
  }
  density_ready_ = true;
}

void Simulation::compute_forces() {
  require_step_end("compute_forces");
  compute_density();
  p_.vpred = p_.vel;
  p_.thermal_pred = p_.thermal;
  p_.set_all_active();
  force_pass("forces");
  forces_ready_ = true;
}

std::vector<uint8_t> Simulation::marked_for(const std::vector<uint8_t>& active) {
  if ((int64_t)active.size() != p_.size()) throw std::invalid_argument("marked_for: wrong length");
  require_step_end("marked_for");
  if (!density_ready_) compute_density();
  rebuild_cells();
  cells_.set_hmax(p_.fball);
  for (int64_t i = 0; i < p_.size(); ++i) p_.active[i] = active[i] != 0;
  p_.list_active();
  mark_density_needs(p_, cells_);
  std::vector<uint8_t> marked(p_.needs_density.begin(), p_.needs_density.end());
  p_.set_all_active();
  p_.set_all_need_density();
  next_rung_ready_ = false;
  return marked;
}

void Simulation::set_u(const ScalarArray& u) {
  if (u.size() != p_.size()) throw std::invalid_argument("set_u: wrong length");
  require_step_end("set_u");
  if (!density_ready_) compute_density();
  for (int64_t i = 0; i < p_.size(); ++i) {
    if (!(u[i] > 0) || !std::isfinite(u[i])) throw std::invalid_argument("set_u: u must be positive and finite");
    p_.thermal[i] = eos_.thermal_from_u(u[i], p_.rho[i]);
    p_.thermal_pred[i] = p_.thermal[i];
    update_thermo(p_, eos_, i);
  }
  forces_ready_ = false;
  next_rung_ready_ = false;
}

void Simulation::set_vel(const Vec3Array& vel) {
  if (vel.rows() != p_.size()) throw std::invalid_argument("set_vel: wrong length");
  require_step_end("set_vel");
  p_.vel = vel;
  for (int k = cfg_.dim; k < 3; ++k) p_.vel.col(k).setZero();
  p_.vpred = p_.vel;
  forces_ready_ = false;
  next_rung_ready_ = false;
}

ScalarArray Simulation::thermo(Thermo which) const {
  const int64_t n = p_.size();
  ScalarArray out(n);
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) {
    const ParticleThermo t = particle_thermo(p_, eos_, i);
    out[i] = which == Thermo::PRESSURE ? t.P : which == Thermo::SOUND ? t.c : t.balsara;
  }
  return out;
}

void Simulation::derive_thermo() {
  const int64_t n = p_.size();
  p_.vpred = p_.vel;
  p_.thermal_pred = p_.thermal;
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) {
    p_.rho_gm1[i] = eos_.rho_factor(p_.rho[i]);
    update_thermo(p_, eos_, i);
  }
}

void Simulation::restore(double time, int64_t steps) {
  set_cell_width();  // as the run had it after its last step (the constructor saw guessed supports)
  // Not checkpointed: derived as the density pass and the closing kicks derive them (the same bits).
  derive_thermo();
  time_ = time;
  steps_ = steps;
  left_mid_step_ = 0;  // the arrays are a checkpoint's now
  thermal_ready_ = density_ready_ = forces_ready_ = true;
  next_rung_ready_ = false;
  list_perm_.clear();
  nb_.gather_valid = false;  // lists are not checkpointed: the limiter searches instead
  rebuild_cells();
}

void Simulation::force_pass(const char* when) {
  phase_ = when;
  ForceResult res;
  {
    PhaseTimer timer(phase_seconds_[PHASE_FORCES]);
    res = sph::compute_forces(p_, nb_, cells_, kernel_, cfg_, eos_, force_scratch_);
  }
  force_interactions += res.interactions;
  if (res.tail >= 0) {
    ++symmetric_force_passes;
    symmetric_three_colour_passes += res.colours % 3 == 0;
    symmetric_tail_particles += res.tail;
  }
  particle_updates += res.updates;
  const std::vector<uint32_t>& list = p_.active_list;
  const int64_t q = first_where((int64_t)list.size(), [&](int64_t q) {
    return !finite3(p_.acc, list[q]) || !std::isfinite(p_.dthermal[list[q]]);
  });
  const int64_t i = q < 0 ? -1 : (int64_t)list[q];
  if (i >= 0 && !finite3(p_.acc, i)) fault(i, "acceleration is not finite");
  if (i >= 0) fault(i, "energy derivative is not finite");
}

// A base step of dDelta in 2^TICK_BITS ticks: each particle's current step runs
// from tick t_start to t_end (a woken particle's step is cut short, so ends are
// stored, not derived from the rung), and `ends` lists who ends when.
struct Simulation::BaseStep {
  BaseStep(double dDelta_, double velocity_damper, std::vector<int64_t>& t_start_, std::vector<int64_t>& t_end_)
      : dDelta(dDelta_), damp_rate(velocity_damper > 0 ? 2.0 * velocity_damper / dDelta_ : 0.0),
        t_start(t_start_), t_end(t_end_) {}
  double dDelta, damp_rate;
  std::vector<int64_t>& t_start;
  std::vector<int64_t>& t_end;
  StepEnds ends;
  StepStats st;
  // The run's counters and phase times at the start, for the step's own.
  int64_t density0 = 0, force0 = 0, updates0 = 0;
  double phase0[PHASE_COUNT] = {};
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  static constexpr int64_t TICKS = int64_t(1) << TICK_BITS;
  static int64_t len(int rung) { return int64_t(1) << (TICK_BITS - rung); }  // of a rung's step
  double time(int64_t ticks) const { return ticks_to_time(ticks, dDelta); }
  double half_step(int64_t i) const { return 0.5 * time(t_end[i] - t_start[i]); }  // of i's current step
};

StepStats Simulation::step(double dDelta) {
  if (!(dDelta > 0)) throw std::invalid_argument("dDelta must be positive");
  require_step_end("step");
  BaseStep b(dDelta, cfg_.velocity_damper, t_start_, t_end_);
  // Each engine keeps its own thread count: another engine in this process (a
  // benchmark alternating 1 and 2 threads) may have set a different one since.
  use_threads(cfg_.threads);
  const CorePlacement placement(cfg_.pin_threads);
  b.st.pinned = placement.pinned();
  begin_step(b);
  // Substep by substep to the next tick a particle's step ends at (the next sync):
  // at the first every particle's step opens, later those that closed at the last.
  for (int64_t T = 0; T < BaseStep::TICKS;) {
    stop_if_interrupted(b);
    T = substep(b, T, T == 0);
    if (T < BaseStep::TICKS) check_substep_bound(b);
  }
  return end_step(b);
}

// Between substeps: a request to stop (a signal) ends the step at its start, or
// (its start not kept) where it is, the engine then refusing to go on from there.
void Simulation::stop_if_interrupted(const BaseStep& b) {
  if (!interrupted || !interrupted()) return;
  restore_saved();
  throw StepInterrupted("step " + std::to_string(steps_ + 1) + " interrupted after " +
                        std::to_string(b.st.substeps) + " substeps");
}

// A base step that needs more than max_substeps substeps is a fault, named by
// its deepest particle.
void Simulation::check_substep_bound(const BaseStep& b) {
  if (cfg_.max_substeps <= 0 || b.st.substeps < cfg_.max_substeps) return;
  int64_t deepest = 0;
  for (int64_t i = 1; i < p_.size(); ++i)
    if (p_.rung[i] > p_.rung[deepest]) deepest = i;
  const int r = p_.rung[deepest];
  fault(deepest, "on rung " + std::to_string(r) + " (a step of dDelta/2^" + std::to_string(r) + " = " +
                     fmt(b.time(BaseStep::len(r))) + ") the base step dDelta = " + fmt(b.dDelta) +
                     " needs more than " + std::to_string(cfg_.max_substeps) +
                     " substeps (iSphMaxSubsteps); expected a dDelta nearer the particles' time steps");
}

// The synchronised start: forces if none are current, the state (with them)
// saved for the guards, every particle's rung, and its step opened from tick 0.
void Simulation::begin_step(BaseStep& b) {
  std::copy(phase_seconds_, phase_seconds_ + PHASE_COUNT, b.phase0);
  b.st.threads = thread_limit();
  // A first force pass needs every particle's list current (not so after set_u or
  // set_vel following a partial substep, or after a restore).
  if (!density_ready_ || (!forces_ready_ && !nb_.gather_valid)) compute_density();
  b.density0 = density_interactions;
  b.force0 = force_interactions;
  b.updates0 = particle_updates;
  if (!forces_ready_) {
    // A fault in this pass leaves the state as it is (the pass writes only its
    // outputs, and forces_ready_ stays false): the last step's saved start is no
    // longer this state.
    saved_valid_ = false;
    renumber_lists();
    p_.set_all_active();
    force_pass("initial forces");
    forces_ready_ = true;
  }
  // Saved with its forces, so that a restored state is one a step starts from.
  if (cfg_.keep_step_start) {
    saved_.save(p_);
    saved_valid_ = true;
  }
  in_step_ = true;
  saved_time_ = time_;
  // Rungs from the criteria at the synchronised start, then the neighbour limiter:
  // found at the end of the last step when nothing changed since.
  if (next_rung_ready_ && next_rung_delta_ == b.dDelta) {
    p_.rung = next_rung_;
  } else {
    renumber_lists();
    start_rungs(b.dDelta);
  }
  next_rung_ready_ = false;
  if (saved_valid_) saved_.rung = p_.rung;
  // The rungs the step starts on (rungs <= TICK_BITS).
  b.st.rung_histogram = histogram(p_.size(), TICK_BITS + 1, [&](int64_t i) { return p_.rung[i]; });
  b.st.dt_min = b.dDelta;
  b.st.dt_max = 0;
  // (t_start, t_end kept between steps: fresh 16 MB blocks at 128^3 cost their page faults every step.)
  const int64_t n = p_.size();
  b.t_start.resize(n);
  b.t_end.resize(n);
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) {
    b.t_start[i] = 0;
    b.t_end[i] = BaseStep::len(p_.rung[i]);
  }
  b.ends.start(b.t_end);
}

// One substep from tick T to the next sync Tn, which it returns: open and drift,
// the density and forces the particles whose steps end at Tn need, their closing
// kicks and new rungs, and the neighbours they wake.
int64_t Simulation::substep(BaseStep& b, int64_t T, bool first) {
  const int64_t n = p_.size();
  const int64_t Tn = b.ends.next();
  phase_ = "drift";
  open_and_drift(b, first ? nullptr : &p_.active_list, Tn, b.time(Tn - T));
  time_ = saved_time_ + b.time(Tn);
  const int64_t nactive = (int64_t)p_.active_list.size();
  mark_density_needs_of_active();
  density_pass("density", nactive != n);  // a full substep rebuilds the cells
  stop_if_interrupted(b);
  force_pass("forces");
  const bool base_end = Tn == BaseStep::TICKS;
  close_steps(b, Tn, base_end);
  // (With every particle active there is none to wake, and the symmetric force
  // pass builds no scatter.)
  if (cfg_.rung_limiter && !base_end && nactive < n) wake_neighbours(b, Tn);
  ++b.st.substeps;
  return Tn;
}

// The start of a substep: the opening kicks of the steps that start now (damping
// first, as pkdgrav3; every particle's at a base step's first substep: openers
// null), the drift by dt to tick Tn (owed by every cell: see integrate/drift.hpp),
// and the active flags and list of the steps that end at Tn (in index order: each
// thread's contiguous range, joined in thread order).
void Simulation::open_and_drift(BaseStep& b, const std::vector<uint32_t>* openers, int64_t Tn, double dt) {
  const int64_t n = p_.size();
  const std::vector<int64_t>& t_start = b.t_start;
  const std::vector<int64_t>& t_end = b.t_end;
  auto open = [&](int64_t i) {
    const double half = b.half_step(i);
    if (b.damp_rate > 0) p_.vel.row(i) *= std::exp(-b.damp_rate * half);
    p_.vpred.row(i) = p_.vel.row(i);
    p_.thermal_pred[i] = p_.thermal[i];
    kick(p_, i, half);
  };
  int64_t shortest = BaseStep::TICKS, longest = 0;  // of the particle steps opened now
  if (openers) {
    const int64_t nopen = (int64_t)openers->size();
#pragma omp parallel for schedule(static) reduction(min : shortest) reduction(max : longest) if (nopen > PARALLEL_MIN)
    for (int64_t k = 0; k < nopen; ++k) {
      const int64_t i = (*openers)[k];
      open(i);
      shortest = std::min(shortest, t_end[i] - t_start[i]);
      longest = std::max(longest, t_end[i] - t_start[i]);
    }
  } else {
#pragma omp parallel for schedule(static) reduction(min : shortest) reduction(max : longest) if (n > PARALLEL_MIN)
    for (int64_t i = 0; i < n; ++i) {
      open(i);
      shortest = std::min(shortest, t_end[i] - t_start[i]);
      longest = std::max(longest, t_end[i] - t_start[i]);
    }
    speeds_.invalidate(cells_);
  }
  if (longest > 0) {
    b.st.dt_min = std::min(b.st.dt_min, b.time(shortest));
    b.st.dt_max = std::max(b.st.dt_max, b.time(longest));
  }
  speeds_.refresh(p_, cells_);  // the cells whose particles were kicked since (every cell at a step's first substep)
  std::vector<uint32_t> ending;
  if (b.ends.take(Tn, t_end, ending)) {
    // The flags of the last substep's active particles (of every particle at a step's first) cleared.
    if (openers) for (uint32_t i : p_.active_list) p_.active[i] = 0;
    else std::fill(p_.active.begin(), p_.active.end(), 0);
    for (uint32_t i : ending) p_.active[i] = 1;
    p_.active_list.swap(ending);
  } else {  // many end now: a scan sets every flag
    indices_where(n, p_.active_list, [&](int64_t i) { return (p_.active[i] = t_end[i] == Tn) != 0; });
  }
  drift_.add(dt, cells_);
  if (!cfg_.lazy_drift) drift_.catch_up_all(p_, cells_);
  cells_.skin += std::sqrt(speeds_.v2max()) * dt;  // no particle moved further from its cell
  check_drift(dt);
}

// The guard against a substep's drift of more than half the box along an axis.
void Simulation::check_drift(double dt) {
  auto too_far = [&](int64_t i, int a) { return !(std::fabs(p_.vel(i, a) * dt) <= 0.5 * cfg_.box[a]); };
  for (int k = 0; k < cfg_.dim; ++k) {
    if (speeds_.vabs_max(k) * dt <= 0.5 * cfg_.box[k]) continue;
    // |v dt| rounds as |v| dt does, so the bound finds every particle the test below does.
    const int64_t bad = first_where(p_.size(), [&](int64_t i) {
      for (int a = 0; a < cfg_.dim; ++a)
        if (too_far(i, a)) return true;
      return false;
    });
    int axis = 0;
    while (!too_far(bad, axis)) ++axis;
    const double dx = p_.vel(bad, axis) * dt;
    fault(bad, std::string("moved ") + fmt(dx) + " along " + AXIS[axis] + " in one substep of " + fmt(dt) +
                   ", more than half the box (" + fmt(0.5 * cfg_.box[axis]) + "); the time step is too long");
  }
}

// Whose density the active particles (those whose steps end now) need: every
// particle's at a full substep (whose density pass rebuilds the cells, bringing
// every particle to now), else those mark_density_needs finds.
void Simulation::mark_density_needs_of_active() {
  if ((int64_t)p_.active_list.size() == p_.size()) {
    p_.set_all_need_density();
    return;
  }
  if (cells_.skin > cells_.skin_max || cfg_.cell_skin <= 0) rebuild_cells();  // else an earlier substep's cells serve
  if (!cells_.reach_valid) {
    PhaseTimer timer(phase_seconds_[PHASE_CELLS]);
    cells_.set_hmax(p_.fball);
  }
  PhaseTimer timer(phase_seconds_[PHASE_MARKING]);
  mark_density_needs(p_, cells_, &drift_);
}

// The closing kicks of the steps that end at Tn, and (but at the base step's
// end) each such particle's next step: its rung from the criteria and the
// limiter, starting at Tn.
void Simulation::close_steps(BaseStep& b, int64_t Tn, bool base_end) {
  const int64_t n = p_.size(), nactive = (int64_t)p_.active_list.size();
  int64_t bad_thermal = n;  // the first particle whose thermal variable went non-positive
#pragma omp parallel for schedule(static) reduction(min : bad_thermal) if (nactive > PARALLEL_MIN)
  for (int64_t k = 0; k < nactive; ++k) {
    const int64_t i = p_.active_list[k];
    kick(p_, i, b.half_step(i));
    speeds_.touch(cells_, i);
    p_.vpred.row(i) = p_.vel.row(i);
    p_.thermal_pred[i] = p_.thermal[i];
    if (!(p_.thermal[i] > 0) || !std::isfinite(p_.thermal[i])) bad_thermal = std::min(bad_thermal, i);
    update_thermo(p_, eos_, i);
    if (base_end) continue;
    const int r = p_.rung[i];
    int rn = rung_from_dt(criterion_dt(p_, i, cfg_), b.dDelta, cfg_);
    if (cfg_.rung_limiter) rn = std::max(rn, force_scratch_.max_nb_rung[i] - 2);
    rn = std::min(rn, rung_limit(cfg_));
    while (rn < r && Tn % BaseStep::len(rn) != 0) ++rn;  // a longer step must start on its own grid
    p_.rung[i] = rn;
    b.t_start[i] = Tn;
    b.t_end[i] = Tn + BaseStep::len(rn);
  }
  if (!base_end) b.ends.add_all(p_.active_list, b.t_end);
  if (bad_thermal < n)
    fault(bad_thermal, std::string(cfg_.isentropic ? "entropy function A" : "internal energy u") + " = " +
                           fmt(p_.thermal[bad_thermal]) + " is not positive");
}

// Wake-up (Saitoh & Makino 2009): an inactive neighbour more than two rungs
// above an active particle has its step cut short to end on the limiter's grid,
// its opening kick corrected to the shorter step.
void Simulation::wake_neighbours(BaseStep& b, int64_t Tn) {
  const int64_t nactive = (int64_t)p_.active_list.size();
  for (int64_t k = 0; k < nactive; ++k) {
    const int64_t i = p_.active_list[k];
    const int floor_rung = (int)p_.rung[i] - 2;
    if (floor_rung <= 0) continue;
    auto wake = [&](int64_t j) {
      if (p_.active[j] || (int)p_.rung[j] >= floor_rung) return;
      const int64_t L = BaseStep::len(floor_rung);
      const int64_t end = (Tn / L + 1) * L;  // the next end a rung floor_rung step can have
      if (end >= b.t_end[j]) return;
      b.ends.move((uint32_t)j, b.t_end[j], end);
      const double cut = 0.5 * (b.time(b.t_end[j] - b.t_start[j]) - b.time(end - b.t_start[j]));
      kick(p_, j, -cut);
      speeds_.touch(cells_, j);
      b.t_end[j] = end;
      p_.rung[j] = floor_rung;
    };
    for (uint32_t j : nb_.gather(i)) wake(j);
    for (int64_t s = nb_.scatter_start[k]; s < nb_.scatter_start[k + 1]; ++s) wake(nb_.scatter[s]);
  }
}

// The step's statistics, the next step's rungs while this step's lists are
// current, and the re-sort.
StepStats Simulation::end_step(BaseStep& b) {
  drift_.clear();  // the last substep was a full one: every particle is current
  ++steps_;
  StepStats& st = b.st;
  st.time = time_;
  while (st.rung_histogram.size() > 1 && st.rung_histogram.back() == 0) st.rung_histogram.pop_back();
  st.density_interactions = density_interactions - b.density0;
  st.force_interactions = force_interactions - b.force0;
  st.particle_updates = particle_updates - b.updates0;
  // The saved start is this step's only: between steps (where a sort moves mass
  // and iorder, which it does not keep) a fault leaves the state as it is.
  saved_valid_ = in_step_ = false;
  // The next step's rungs while this step's closing lists are current (the sort
  // below does not renumber them), kept aside: rung stays what this step used.
  if (nb_.gather_valid) {
    const IntArray used = p_.rung;
    start_rungs(b.dDelta);
    next_rung_ = p_.rung;
    p_.rung = used;  // copied into its buffer (same size): numpy views stay valid
    next_rung_delta_ = b.dDelta;
    next_rung_ready_ = true;
  }
  sort_by_cell();
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - b.started).count();
  double timed = 0;
  for (int k = 0; k < PHASE_COUNT; ++k) {
    if (k == PHASE_INTEGRATE) continue;
    st.phase_seconds[k] = phase_seconds_[k] - b.phase0[k];
    timed += st.phase_seconds[k];
  }
  st.phase_seconds[PHASE_INTEGRATE] = st.seconds - timed;  // kicks, drift, rungs, limiter, bookkeeping
  st.totals = totals();
  return st;
}

}  // namespace sph
