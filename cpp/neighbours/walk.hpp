// The one neighbour walk every pass uses: all j with |r_ij| < radius around particle i.
#pragma once
#include <cmath>
#include <vector>

#include "neighbours/cells.hpp"

namespace sph {

// Calls fn(j, d, r2) for every particle j (i itself included, with d = 0) closer
// than `radius` to particle i; d = x_i - x_j with the minimum image, computed as
// (x_i - x_j) - shift so that d_ji = -d_ij exactly. `scratch` is a per-thread buffer.
// Per-thread search state: the cells near the last cell searched. Particles are
// sorted by cell, so consecutive searches mostly reuse the list.
struct NeighbourScratch {
  int key[6] = {-1, -1, -1, -1, -1, -1};
  const CellList* owner = nullptr;
  std::vector<CellList::Near> cells;
};

template <typename Fn>
inline void for_each_neighbour(const CellList& cells, const Vec3Array& pos, int64_t i, double radius,
                               NeighbourScratch& scratch, Fn&& fn) {
  // From the cell i is listed in (its coordinates are that cell's image), whose
  // particles, like every listed particle, may sit up to skin outside it.
  int c[3];
  cells.cell_coords(cells.cell_of[i], c);
  const double search = radius + cells.skin, walk = cells.walk(radius);  // as Drift::catch_up_walk
  int key[6] = {c[0], c[1], c[2], 0, 0, 0};
  for (int k = 0; k < cells.dim; ++k) key[3 + k] = (int)std::ceil(walk / cells.width[k]);
  bool same = scratch.owner == &cells;
  for (int k = 0; k < 6 && same; ++k) same = key[k] == scratch.key[k];
  if (!same) {
    cells.cells_near(c, walk, scratch.cells);
    for (int k = 0; k < 6; ++k) scratch.key[k] = key[k];
    scratch.owner = &cells;
  }
  const double r2max = radius * radius;
  const double* xi = &pos(i, 0);
  for (const CellList::Near& nc : scratch.cells) {
    // Skip cells whose nearest point is out of reach.
    double gap2 = 0.0;
    for (int k = 0; k < cells.dim; ++k) {
      const double g = xi[k] < nc.lo[k] ? nc.lo[k] - xi[k] : (xi[k] > nc.hi[k] ? xi[k] - nc.hi[k] : 0.0);
      gap2 += g * g;
    }
    if (gap2 >= search * search) continue;
    const int64_t end = cells.start[nc.cell + 1];
    for (int64_t s = cells.start[nc.cell]; s < end; ++s) {
      const int64_t j = cells.index[s];
      const double* xj = &pos(j, 0);
      double d[3];
      for (int k = 0; k < 3; ++k) d[k] = (xi[k] - xj[k]) - nc.shift[k];  // bit for bit what separation() gives
      const double r2 = norm2(d);
      if (r2 < r2max) fn(j, d, r2);
    }
  }
}

}  // namespace sph
