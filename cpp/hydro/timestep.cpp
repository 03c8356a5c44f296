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

int64_t limit_rungs(Particles& p, const NeighbourLists& nb, const CellList& cells, const Config& cfg) {
  const int64_t n = p.size(), nc = cells.ncells();
  // A particle can be raised only if some cell its support reaches holds a rung
  // more than 2 above its own: the largest rung around each cell lets most of a
  // quiet box skip its neighbour loops, and whole cells are skipped when even
  // their lowest rung is high enough. Each pass reads the rungs of the last
  // (raised particles are applied after it), so the result is the same
  // fixed point in any order.
  std::vector<double> cell_h(nc);
  std::vector<int32_t> cell_lo(nc), cell_hi(nc), around;
  std::vector<uint8_t> dirty(nc, 1);
  double wmin = cells.width[0];
  for (int k = 1; k < cells.dim; ++k) wmin = std::min(wmin, cells.width[k]);
  std::vector<std::vector<std::pair<uint32_t, int32_t>>> parts;
  int64_t raised_total = 0;
  for (int pass = 0; pass < 64; ++pass) {
    // (Parallel by the particles the cells hold: a thin tube's 100 cells hold 18k.)
#pragma omp parallel for schedule(dynamic, 8) if (n > PARALLEL_MIN)
    for (int64_t c = 0; c < nc; ++c) {
      if (!dirty[c]) continue;
      dirty[c] = 0;
      int32_t lo = INT32_MAX, hi = 0;
      double h = 0.0;
      for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
        const int64_t i = cells.index[q];
        lo = std::min(lo, p.rung[i]);
        hi = std::max(hi, p.rung[i]);
        h = std::max(h, p.fball[i]);
      }
      cell_lo[c] = lo;
      cell_hi[c] = hi;
      if (pass == 0) cell_h[c] = h;
    }
    around = cell_hi;
    cells.max_filter(around, 1);
    int64_t raised = 0;
#pragma omp parallel reduction(+ : raised) if (n > PARALLEL_MIN)
    {
#pragma omp single
      {
        parts.resize(thread_count());
        for (auto& v : parts) v.clear();
      }
      std::vector<std::pair<uint32_t, int32_t>>& mine = parts[thread_index()];
      NeighbourScratch scratch;
      std::vector<CellList::Near> near;
#pragma omp for schedule(dynamic, 16)
      for (int64_t c = 0; c < nc; ++c) {
        // Neighbours of a particle listed here: within its support, each up to skin
        // from its cell; the 27 cells around hold them unless the support is wider.
        const double reach = cell_h[c] + 2 * cells.skin;
        int32_t top = around[c];
        if (reach > wmin) {
          int cc[3];
          cells.cell_coords(c, cc);
          cells.cells_near(cc, reach, near);
          top = 0;
          for (const CellList::Near& nc_ : near) top = std::max(top, cell_hi[nc_.cell]);
        }
        if (top - 2 <= cell_lo[c]) continue;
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
    for (const auto& part : parts)
      for (const auto& e : part) {
        p.rung[e.first] = e.second;
        dirty[cells.cell_of[e.first]] = 1;
      }
    raised_total += raised;
    if (raised == 0) break;
  }
  return raised_total;
}

}  // namespace sph
