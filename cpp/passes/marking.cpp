#include "passes/marking.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "neighbours/cell_batch.hpp"
#include "parallel.hpp"

namespace sph {

namespace {

// One thread's buffers for the marking.
struct MarkScratch {
  CellBatch batch;
  std::vector<uint32_t> k;
  std::vector<double> dx, dy, dz, r2;
};

// The active particles of cell c mark every j with r < max(H_i, H_j), appending
// the ones not yet marked to `mine`. No H_j around the cell exceeds its reach.
void mark_from_active_cell(Particles& p, const CellList& cells, int64_t c, double Hmax, MarkScratch& s,
                           std::vector<uint32_t>& mine) {
  const double* fball = p.fball.data();
  const double reach = cells.reach[c];
  CellBatch& batch = s.batch;
  batch.build(cells, p.pos, c, std::max(Hmax, reach), fball);
  const size_t room = batch.size() + 8;
  if (s.k.size() < room) { s.k.resize(room); s.dx.resize(room); s.dy.resize(room); s.dz.resize(room); s.r2.resize(room); }
  for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
    const int64_t i = cells.index[q];
    if (!p.active[i]) continue;
    const double Hi = fball[i], Hi2 = Hi * Hi;
    const int64_t hits = batch.select(&p.pos(i, 0), std::max(Hi, reach), cells.dim, s.k.data(), s.dx.data(),
                                      s.dy.data(), s.dz.data(), s.r2.data());
    for (int64_t h = 0; h < hits; ++h) {
      const double Hj = batch.h[s.k[h]], r2 = s.r2[h];
      if (!(r2 < Hi2 || r2 < Hj * Hj)) continue;
      const uint32_t j = batch.j[s.k[h]];
      // Each particle listed once (or, when two threads race to it, twice: unique after).
      uint8_t seen;
#pragma omp atomic read
      seen = p.needs_density[j];
      if (seen) continue;
#pragma omp atomic write
      p.needs_density[j] = 1;
      mine.push_back(j);
    }
  }
}

// Each inactive particle i of cell c is marked if an active j has r < max(H_i, H_j)
// and r < max(H_i, reach) (the radius a selection around i would use; reach bounds
// every H_j around c, so this changes nothing). Each flag comes from the cheapest
// exact search that can decide it.
void mark_inactive_cell(Particles& p, const CellList& cells, int64_t c, double Hmax,
                        const std::vector<uint8_t>& active_near, MarkScratch& s) {
  if (!active_near[c]) return;  // (the flags are already 0)
  const double* fball = p.fball.data();
  const double reach = cells.reach[c];
  auto decides = [&](double d2, double Hi, double Hj) {
    const double R = std::max(Hi, reach);
    return d2 < R * R && (d2 < Hi * Hi || d2 < Hj * Hj);
  };
  // Most have an active particle in their own cell (the batch holds it unshifted,
  // with this d2). Only this thread writes the flags of c's particles.
  bool rest = false;
  for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
    const int64_t i = cells.index[q];
    if (p.active[i]) continue;
    const double* xi = &p.pos(i, 0);
    bool hit = false;
    for (int64_t q2 = cells.start[c]; q2 < cells.start[c + 1] && !hit; ++q2) {
      const int64_t j = cells.index[q2];
      if (!p.active[j]) continue;
      const double* xj = &p.pos(j, 0);
      const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
      hit = decides(dx * dx + dy * dy + dz * dz, fball[i], fball[j]);
    }
    p.needs_density[i] = hit;
    rest |= !hit;
  }
  if (!rest) return;
  CellBatch& batch = s.batch;
  batch.build(cells, p.pos, c, std::max(Hmax, reach), fball);
  for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
    const int64_t i = cells.index[q];
    if (p.active[i] || p.needs_density[i]) continue;
    const double Hi = fball[i];
    p.needs_density[i] = batch.any_within(&p.pos(i, 0), std::max(Hi, reach), cells.dim, [&](int64_t e, double d2) {
      return p.active[batch.j[e]] && decides(d2, Hi, batch.h[e]);
    });
  }
}

// Whether a cell has an active particle within the cells any batch around it
// would copy (reach + 2 skin): most of a tube's quiet side has none, and skips
// its batches.
std::vector<uint8_t> cells_near_active(const Particles& p, const CellList& cells) {
  std::vector<uint8_t> active_near(cells.ncells(), 0);
  for (uint32_t i : p.active_list) active_near[cells.cell_of[i]] = 1;
  double walk = 0.0;
  for (int64_t c = 0; c < cells.ncells(); ++c) walk = std::max({walk, cells.reach[c], cells.hmax[c]});
  walk += 2 * cells.skin;
  int span = 0;
  for (int k = 0; k < cells.dim; ++k) span = std::max(span, (int)std::ceil(walk / cells.width[k]));
  cells.max_filter(active_near, span);
  return active_near;
}

// The cells the marking's batches copy, drifted to now: those around the
// searching cells `todo` (of largest support hmax) from the active side, every
// cell from the inactive one.
void drift_for_marking(Particles& p, const CellList& cells, Drift& drift, bool from_active,
                       const std::vector<int64_t>& todo, const std::vector<double>& hmax) {
  if (!from_active) {
    drift.catch_up_all(p, cells);
    return;
  }
  for (size_t t = 0; t < todo.size(); ++t) {
    if (hmax[t] == 0.0) continue;
    int cc[3];
    cells.cell_coords(todo[t], cc);
    drift.need(cells, cc, cc, std::max(hmax[t], cells.reach[todo[t]]));
  }
  drift.catch_up_needed(p, cells);
}

// The flags are the marks, so the flagged particles in index order are the
// density list: found by a parallel scan, unless the active side's marks (per
// thread, `marked`, from_active) are so few that one thread's sort of them is
// cheaper (a serial sort of many holds the other threads).
void list_marked(Particles& p, bool from_active, const std::vector<ThreadVector<uint32_t>>& marked) {
  const int64_t n = p.size();
  size_t nmarked = 0;
  for (const auto& m : marked) nmarked += m.size();
  if (from_active && nmarked * 16 < (size_t)n) {
    p.density_list.clear();
    for (const auto& m : marked) p.density_list.insert(p.density_list.end(), m.begin(), m.end());
    std::sort(p.density_list.begin(), p.density_list.end());
    p.density_list.erase(std::unique(p.density_list.begin(), p.density_list.end()), p.density_list.end());
  } else {
    indices_where(n, p.density_list, [&](int64_t i) { return p.needs_density[i] != 0; });
  }
}

}  // namespace

void mark_density_needs(Particles& p, const CellList& cells, Drift* drift) {
  const int64_t n = p.size(), nactive = (int64_t)p.active_list.size();
  // From whichever side is smaller: the active particles mark their neighbours,
  // or each inactive particle looks for an active one. The same set either way.
  const bool from_active = 2 * nactive <= n;
  std::vector<uint8_t> active_near;
  if (from_active) {
    for (uint32_t i : p.density_list) p.needs_density[i] = 0;  // the last substep's marks
  } else {
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
    for (int64_t i = 0; i < n; ++i) p.needs_density[i] = p.active[i];
    active_near = cells_near_active(p, cells);
  }
  // The cells to search from: those of the active particles, or every cell.
  const std::vector<int64_t> todo = from_active ? cells_of(p.active_list, cells) : cells.morton;
  const int64_t ntodo = (int64_t)todo.size();
  const double* fball = p.fball.data();
  // The largest support of the particles of each cell that search: active ones
  // (from_active) or inactive ones.
  std::vector<double> hmax(ntodo);
#pragma omp parallel for schedule(static) if (ntodo > 64)
  for (int64_t t = 0; t < ntodo; ++t)
    hmax[t] = cell_max(cells, todo[t], [&](int64_t i) { return (bool)p.active[i] == from_active; },
                       [&](int64_t i) { return fball[i]; });
  if (drift) drift_for_marking(p, cells, *drift, from_active, todo, hmax);
  std::vector<ThreadVector<uint32_t>> marked;  // per thread, from_active
#pragma omp parallel if (n > PARALLEL_MIN)
  {
    const int nt = thread_count(), tid = thread_index();
#pragma omp single
    marked.resize(nt);
    MarkScratch s;
#pragma omp for schedule(dynamic, 4)
    for (int64_t t = 0; t < ntodo; ++t) {
      const int64_t c = todo[t];
      const double Hmax = hmax[t];
      if (Hmax == 0.0) continue;
      if (from_active) mark_from_active_cell(p, cells, c, Hmax, s, marked[tid]);
      else mark_inactive_cell(p, cells, c, Hmax, active_near, s);
    }
  }
  list_marked(p, from_active, marked);
}

}  // namespace sph
