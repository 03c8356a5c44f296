// The lazy drift. A substep with few active particles reads the particles of few
// cells (the batches of its marking and density passes); only those cells are
// drifted to its time. Every other cell owes the substeps it missed and catches up
// when a pass first reads it, or at the base step's end (a full substep), by
// replaying the drifts it missed in order: each particle sees the same additions
// as when every particle drifts every substep, so the results have the same bits.
// A replay needs only the substeps' dt: between its kicks an inactive particle's
// vel, acc and dthermal are fixed, and kicks touch only particles whose cells are
// current (the active ones and their neighbours).
#pragma once
#include <cstdint>
#include <vector>

#include "neighbours/cells.hpp"
#include "particles.hpp"

namespace sph {

// The drifts dts[0..m) of particle i, in order: position, predicted velocity and
// predicted thermal variable. Every drift goes through here, so each addition
// rounds alike (the build never fuses multiply-adds).
void drift_particle(Particles& p, int64_t i, const double* dts, int m, int dim);
// The same for the particles first..first+count-1 (consecutive indices).
void drift_range(Particles& p, int64_t first, int64_t count, const double* dts, int m, int dim);

class Drift {
 public:
  // Nothing owed: every particle is at the current time (between steps, and after
  // a guard restored the start of a step).
  void clear() { dts_.clear(); done_.clear(); }
  // A substep's drift by dt, owed by every cell from now on.
  void add(double dt, const CellList& cells);
  // Bring every cell to the current time (before anything reads all particles).
  void catch_up_all(Particles& p, const CellList& cells);
  // Note the cells a search of `radius` around the particles of cells lo..hi (grid
  // coordinates, inclusive) reads, as CellBatch::build walks them.
  void need(const CellList& cells, const int* lo, const int* hi, double radius);
  // Bring the noted cells to the current time (in parallel) and forget the notes.
  void catch_up_needed(Particles& p, const CellList& cells);
  // The cells a neighbour walk of `radius` from particle i reads, from inside a
  // parallel pass (a support grown past its batch): serialised, and rare.
  void catch_up_walk(Particles& p, const CellList& cells, int64_t i, double radius);
  // The cells were rebuilt, every particle current (rebuilds catch up first).
  void rebuilt(const CellList& cells) { done_.assign(cells.ncells(), (int32_t)dts_.size()); }
  int64_t walks = 0;  // catch_up_walk calls that had drifts to replay (for the tests)

 private:
  void catch_up_cell(Particles& p, const CellList& cells, int64_t c);
  std::vector<double> dts_;      // this base step's substep drifts so far
  std::vector<int32_t> done_;    // per cell: how many of dts_ its particles have had
  std::vector<uint8_t> needed_;  // per cell: noted by need()
  std::vector<int64_t> noted_;   // the noted cells
  std::vector<CellList::Near> near_;
};

// The largest speed and per-axis |v| over all particles, from per-cell maxima
// recomputed only for the cells whose particles were kicked: the skin and the
// half-box guard need them every substep, and a substep need not read every
// particle for them.
class CellSpeeds {
 public:
  // Every cell to be recomputed (new cells, or every particle kicked).
  void invalidate(const CellList& cells);
  // The cell of particle i had a velocity changed (from any thread).
  void touch(const CellList& cells, int64_t i) {
    uint8_t& stale = stale_[cells.cell_of[i]];
#pragma omp atomic write
    stale = 1;
  }
  // Recompute the stale cells; then the maxima over all particles.
  void refresh(const Particles& p, const CellList& cells);
  double v2max() const { return v2max_; }
  // The largest |v_k| (NaN if any is NaN: the guard must see it).
  double vabs_max(int k) const { return vabs_max_[k]; }

 private:
  // The maxima of cell c, from its particles (no longer stale).
  void measure(const Particles& p, const CellList& cells, int64_t c);
  std::vector<uint8_t> stale_;
  std::vector<double> v2_, vabs_;  // per cell; vabs_ 3 per cell
  double v2max_ = 0, vabs_max_[3] = {0, 0, 0};
};

}  // namespace sph
