#include "hydro/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <climits>
#include <limits>

#include "neighbours/walk.hpp"
#include "parallel.hpp"

namespace sph {

int rung_limit(const Config& cfg) { return std::max(0, std::min(cfg.max_rung - 1, TICK_BITS)); }

int rung_from_dt(double dt, double dDelta, const Config& cfg) {
  const int limit = rung_limit(cfg);
  // The smallest n with dDelta / 2^n <= dt: the step never exceeds the criterion.
  // (pkdgrav3 takes one rung less, a step of up to twice the criterion; in a
  // point blast that costs 8 % of the energy at dEtaCourant 0.3, against 0.9 %.)
  // pkdgrav3: the smallest n with dDelta / 2^(n+1) <= dt.
  const int shift = cfg.pkdgrav_steps ? 1 : 0;
  int n = 0;
  double step = shift ? 0.5 * dDelta : dDelta;  // dDelta / 2^(n + shift), halved exactly (no libm call)
  while (n < limit && step > dt) {
    ++n;
    step *= 0.5;
  }
  return n;
}

namespace {

// Per cell: its lowest and highest rung, the highest in the cells next to it, and
// the largest support of its particles (taken once: supports do not change here).
struct CellRungs {
  std::vector<double> h;
  std::vector<int32_t> lo, hi, around;
  std::vector<uint8_t> dirty;  // a rung changed since lo and hi were taken
  double wmin;                 // the narrowest cell width
  explicit CellRungs(const CellList& cells) : h(cells.ncells()), lo(cells.ncells()), hi(cells.ncells()),
                                              dirty(cells.ncells(), 1), wmin(cells.width[0]) {
    for (int k = 1; k < cells.dim; ++k) wmin = std::min(wmin, cells.width[k]);
  }
};
using Raises = std::vector<std::vector<std::pair<uint32_t, int32_t>>>;  // (particle, new rung), per thread

void take_cell_rungs(const Particles& p, const CellList& cells, CellRungs& cr, bool first_pass) {
  const int64_t n = p.size(), nc = cells.ncells();
  // (Parallel by the particles the cells hold: a thin tube's 100 cells hold 18k.)
#pragma omp parallel for schedule(dynamic, 8) if (n > PARALLEL_MIN)
  for (int64_t c = 0; c < nc; ++c) {
    if (!cr.dirty[c]) continue;
    cr.dirty[c] = 0;
    int32_t lo = INT32_MAX, hi = 0;
    double h = 0.0;
    for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
      const int64_t i = cells.index[q];
      lo = std::min(lo, p.rung[i]);
      hi = std::max(hi, p.rung[i]);
      h = std::max(h, p.fball[i]);
    }
    cr.lo[c] = lo;
    cr.hi[c] = hi;
    if (first_pass) cr.h[c] = h;
  }
  cr.around = cr.hi;
  cells.max_filter(cr.around, 1);
}

// The highest rung a neighbour of a particle of cell c can have: in the 27 cells
// around unless its support (each neighbour up to skin from its cell) is wider.
int32_t top_rung_near(const CellList& cells, const CellRungs& cr, int64_t c, std::vector<CellList::Near>& near) {
  const double reach = cr.h[c] + 2 * cells.skin;
  if (reach <= cr.wmin) return cr.around[c];
  int cc[3];
  cells.cell_coords(c, cc);
  cells.cells_near(cc, reach, near);
  int32_t top = 0;
  for (const CellList::Near& nc : near) top = std::max(top, cr.hi[nc.cell]);
  return top;
}

// One pass: each particle with a neighbour more than 2 rungs above it, listed in
// `raises` with that rung - 2 (applied by the caller after the pass). Returns how many.
int64_t find_raises(const Particles& p, const NeighbourLists& nb, const CellList& cells, const CellRungs& cr,
                    Raises& raises) {
  const int64_t n = p.size(), nc = cells.ncells();
  int64_t raised = 0;
#pragma omp parallel reduction(+ : raised) if (n > PARALLEL_MIN)
  {
#pragma omp single
    {
      raises.resize(thread_count());
      for (auto& v : raises) v.clear();
    }
    std::vector<std::pair<uint32_t, int32_t>>& mine = raises[thread_index()];
    NeighbourScratch scratch;
    std::vector<CellList::Near> near;
#pragma omp for schedule(dynamic, 16)
    for (int64_t c = 0; c < nc; ++c) {
      const int32_t top = top_rung_near(cells, cr, c, near);
      if (top - 2 <= cr.lo[c]) continue;
      for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
        const int64_t i = cells.index[q];
        int r = p.rung[i];
        if (top - 2 <= r) continue;  // no neighbour rung can raise it
        if (nb.gather_valid) {  // the density pass's lists: no search
          for (uint32_t j : nb.gather(i)) r = std::max(r, (int)p.rung[j] - 2);
        } else {  // the same neighbours by a search: r^2 < H_i^2, the lists' own test
          const double H = p.fball[i];
          for_each_neighbour(cells, p.pos, i, H, scratch,
                             [&](int64_t j, const double*, double) { r = std::max(r, (int)p.rung[j] - 2); });
        }
        if (r > p.rung[i]) {
          mine.push_back({(uint32_t)i, r});
          ++raised;
        }
      }
    }
  }
  return raised;
}

}  // namespace

int64_t limit_rungs(Particles& p, const NeighbourLists& nb, const CellList& cells, const Config& cfg) {
  // A particle can be raised only if some cell its support reaches holds a rung
  // more than 2 above its own: the largest rung around each cell lets most of a
  // quiet box skip its neighbour loops, and whole cells are skipped when even
  // their lowest rung is high enough. Each pass reads the rungs of the last
  // (raised particles are applied after it), so the result is the same
  // fixed point in any order.
  CellRungs cr(cells);
  Raises raises;
  int64_t raised_total = 0;
  for (int pass = 0; pass < 64; ++pass) {
    take_cell_rungs(p, cells, cr, pass == 0);
    const int64_t raised = find_raises(p, nb, cells, cr, raises);
    for (const auto& part : raises)
      for (const auto& e : part) {
        p.rung[e.first] = e.second;
        cr.dirty[cells.cell_of[e.first]] = 1;
      }
    raised_total += raised;
    if (raised == 0) break;
  }
  return raised_total;
}

}  // namespace sph
