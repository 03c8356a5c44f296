// The one neighbour walk every pass uses: all j with |r_ij| < radius around particle i.
#pragma once
#include <vector>

#include "cells.hpp"

namespace sph {

// Calls fn(j, d, r2) for every particle j (i itself included, with d = 0) closer
// than `radius` to particle i; d = x_i - x_j with the minimum image. `scratch`
// is a per-thread buffer of cell ids.
template <typename Fn>
inline void for_each_neighbour(const CellList& cells, const Vec3Array& pos, int64_t i, double radius,
                               std::vector<int64_t>& scratch, Fn&& fn) {
  int c[3];
  cells.coords_of(&pos(i, 0), c);
  cells.cells_near(c, radius, scratch);
  const double r2max = radius * radius;
  const double* xi = &pos(i, 0);
  for (int64_t cell : scratch) {
    for (int64_t s = cells.start[cell]; s < cells.start[cell + 1]; ++s) {
      const int64_t j = cells.index[s];
      double d[3];
      separation(xi, &pos(j, 0), cells.box, cells.dim, d);
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (r2 < r2max) fn(j, d, r2);
    }
  }
}

}  // namespace sph
