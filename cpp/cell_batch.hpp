// The particles around one cell, copied into contiguous arrays once for all the
// cell's particles: each particle's search is then a loop over flat arrays the
// compiler vectorises, not a walk through cells and scattered positions.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "cells.hpp"

namespace sph {

struct CellBatch {
  // One near cell: its slice of the arrays, its periodic shift and extent.
  struct Segment {
    int64_t begin, end;
    double shift[3];
    double lo[3], hi[3];
  };
  std::vector<Segment> segments;
  bool per_pair[3] = {false, false, false};  // axes walked in full: minimum image per pair
  bool any_per_pair = false;
  double radius = 0;                         // every particle within this of the cell is here
  std::vector<uint32_t> j;                   // particle index
  std::vector<double> x, y, z;               // unshifted positions
  std::vector<CellList::Near> near;          // scratch for cells_near

  int64_t size() const { return (int64_t)j.size(); }

  // Every particle within `radius` of any point of cell `c`.
  void build(const CellList& cells, const Vec3Array& pos, int64_t c, double radius_) {
    radius = radius_;
    const int cc[3] = {(int)(c % cells.ncell[0]), (int)((c / cells.ncell[0]) % cells.ncell[1]),
                       (int)(c / ((int64_t)cells.ncell[0] * cells.ncell[1]))};
    cells.cells_near(cc, radius, near);
    double clo[3], chi[3];
    for (int k = 0; k < 3; ++k) {
      clo[k] = -0.5 * cells.box[k] + cc[k] * cells.width[k];
      chi[k] = clo[k] + cells.width[k];
    }
    segments.clear();
    j.clear(); x.clear(); y.clear(); z.clear();
    any_per_pair = false;
    for (int k = 0; k < 3; ++k) {
      per_pair[k] = !near.empty() && near[0].per_pair[k];
      any_per_pair = any_per_pair || per_pair[k];
    }
    for (const CellList::Near& nc : near) {
      double gap2 = 0.0;  // between the two cells' boxes
      for (int k = 0; k < cells.dim; ++k) {
        if (nc.per_pair[k]) continue;
        const double g = std::max({0.0, nc.lo[k] - chi[k], clo[k] - nc.hi[k]});
        gap2 += g * g;
      }
      if (gap2 >= radius * radius) continue;
      const int64_t b = cells.start[nc.cell], e = cells.start[nc.cell + 1];
      if (b == e) continue;
      Segment s;
      s.begin = size();
      for (int64_t q = b; q < e; ++q) {
        const int64_t pj = cells.index[q];
        j.push_back((uint32_t)pj);
        x.push_back(pos(pj, 0)); y.push_back(pos(pj, 1)); z.push_back(pos(pj, 2));
      }
      s.end = size();
      for (int k = 0; k < 3; ++k) { s.shift[k] = nc.shift[k]; s.lo[k] = nc.lo[k]; s.hi[k] = nc.hi[k]; }
      segments.push_back(s);
    }
  }

  // Calls hit(k, dx, dy, dz, r2) for every batch entry k closer than R to point xi
  // (R <= radius), d = x_i - x_j minimum image, computed as (x_i - x_j) - shift so
  // that it is bit for bit what separation() gives. Entries are written to the
  // caller's arrays branch-free: out_k[n] = k, ...; n += (r2 < R2).
  int64_t select(const double* xi, double R, const double* box, int dim, uint32_t* out_k, double* out_dx,
                 double* out_dy, double* out_dz, double* out_r2) const {
    const double R2 = R * R;
    int64_t n = 0;
    for (const Segment& s : segments) {
      double gap2 = 0.0;
      for (int k = 0; k < dim; ++k) {
        if (per_pair[k]) continue;
        const double g = xi[k] < s.lo[k] ? s.lo[k] - xi[k] : (xi[k] > s.hi[k] ? xi[k] - s.hi[k] : 0.0);
        gap2 += g * g;
      }
      if (gap2 >= R2) continue;
      const double sx = s.shift[0], sy = s.shift[1], sz = s.shift[2];
      const double x0 = xi[0], y0 = xi[1], z0 = xi[2];
      if (!any_per_pair) {
        for (int64_t k = s.begin; k < s.end; ++k) {
          const double dx = (x0 - x[k]) - sx, dy = (y0 - y[k]) - sy, dz = (z0 - z[k]) - sz;
          const double r2 = dx * dx + dy * dy + dz * dz;
          out_k[n] = (uint32_t)k; out_dx[n] = dx; out_dy[n] = dy; out_dz[n] = dz; out_r2[n] = r2;
          n += (r2 < R2);
        }
      } else {
        const double* xs[3] = {x.data(), y.data(), z.data()};
        for (int64_t k = s.begin; k < s.end; ++k) {
          double d[3];
          for (int a = 0; a < 3; ++a) {
            double v = xi[a] - xs[a][k];
            if (!per_pair[a]) v -= s.shift[a];
            else if (v > 0.5 * box[a]) v -= box[a];  // as separation() does
            else if (v < -0.5 * box[a]) v += box[a];
            d[a] = v;
          }
          const double r2 = norm2(d);
          out_k[n] = (uint32_t)k; out_dx[n] = d[0]; out_dy[n] = d[1]; out_dz[n] = d[2]; out_r2[n] = r2;
          n += (r2 < R2);
        }
      }
    }
    return n;
  }
};

}  // namespace sph
