#include "timestep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "neighbours.hpp"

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
  while (n < limit && std::ldexp(dDelta, -(n + shift)) > dt) ++n;
  return n;
}

double criterion_dt(const Particles& p, int64_t i, const Config& cfg) {
  double dt = std::numeric_limits<double>::infinity();
  if (cfg.courant_step) dt = std::min(dt, p.dt_courant[i]);
  if (cfg.accel_step) dt = std::min(dt, p.dt_accel[i]);
  return dt;
}

int64_t limit_rungs(Particles& p, const NeighbourLists& nb, const CellList& cells, const Config& cfg) {
  const int64_t n = p.size(), nc = cells.ncells();
  int64_t raised_total = 0;
  std::vector<int32_t> next(n);
  // A particle can be raised only if some cell its support reaches holds a rung
  // more than 2 above its own: the largest rung around each cell lets most of a
  // quiet box skip its neighbour loops.
  std::vector<int32_t> cell_rung(nc), around(nc);
  std::vector<double> cell_h(nc);
  for (int pass = 0; pass < 64; ++pass) {
    int64_t raised = 0;
#pragma omp parallel reduction(+ : raised) if (n > PARALLEL_MIN)
    {
      NeighbourScratch scratch;
      std::vector<CellList::Near> near;
#pragma omp for schedule(static)
      for (int64_t c = 0; c < nc; ++c) {
        int32_t rmax = 0;
        double hmax = 0.0;
        for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
          rmax = std::max(rmax, p.rung[cells.index[q]]);
          hmax = std::max(hmax, p.fball[cells.index[q]]);
        }
        cell_rung[c] = rmax;
        cell_h[c] = hmax;
      }
#pragma omp for schedule(dynamic, 16)
      for (int64_t c = 0; c < nc; ++c) {
        int cc[3];
        cells.cell_coords(c, cc);
        // Neighbours of a particle listed here: within its support, each up to skin from its cell.
        cells.cells_near(cc, cell_h[c] + 2 * cells.skin, near);
        int32_t rmax = 0;
        for (const CellList::Near& nc_ : near) rmax = std::max(rmax, cell_rung[nc_.cell]);
        around[c] = rmax;
      }
#pragma omp for schedule(dynamic, 64)
      for (int64_t i = 0; i < n; ++i) {
        int r = p.rung[i];
        if (around[cells.cell_of[i]] - 2 <= r) {
          // no neighbour rung can raise it
        } else if (nb.gather_valid) {  // the density pass's lists: no search
          for (uint32_t j : nb.gather(i)) r = std::max(r, (int)p.rung[j] - 2);
        } else {  // the same neighbours (r < H_i, tested as the density pass tests it) by a search
          const double H = p.fball[i];
          for_each_neighbour(cells, p.pos, i, H, scratch, [&](int64_t j, const double*, double r2) {
            if (std::sqrt(r2) < H) r = std::max(r, (int)p.rung[j] - 2);
          });
        }
        next[i] = r;
        if (r > p.rung[i]) ++raised;
      }
    }
    for (int64_t i = 0; i < n; ++i) p.rung[i] = next[i];
    raised_total += raised;
    if (raised == 0) break;
  }
  return raised_total;
}

}  // namespace sph
