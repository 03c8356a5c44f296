// Periodic cell list over a rectangular box [-L/2, L/2)^d centred on the origin.
// Cells are at least as wide as the largest search radius, so a search walks the
// cells within ceil(radius / width) along each axis, each at the periodic image
// it is seen at. An axis of few cells is walked over as many images of its cells
// as the radius spans: a search radius below half the box (every support is
// capped there) meets at most one image of any particle, so no pair is found twice.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "parallel.hpp"
#include "particles.hpp"
#include "simd/lanes.hpp"

namespace sph {

struct CellList {
  int dim = 3;
  double box[3] = {1, 1, 1};
  int ncell[3] = {1, 1, 1};
  double width[3] = {1, 1, 1};
  std::vector<int64_t> start;  // first slot of each cell in `index` (size ncells + 1)
  std::vector<uint32_t> index;  // particle indices grouped by cell (n < 2^32)
  // Within a cell the particles are grouped into XBINS slabs along x by their x
  // at the build: sub_start[c * XBINS + b] is the first slot of slab b of cell c
  // (size ncells * XBINS + 1), so a search skips the slabs out of its x reach.
  static constexpr int XBINS = 4;
  std::vector<int64_t> sub_start;
  std::vector<uint32_t> cell_of;  // (ncells <= 2^30: grid)
  std::vector<double> hmax;   // largest fBall in each cell
  std::vector<double> reach;  // largest fBall of any cell whose supports can touch this cell
  // Particles move after the build while the list is kept (a substep with few
  // active particles does not rebuild it): skin bounds how far any particle is
  // from the cell it is listed in; searches widen their cell walks by it, never
  // their distance tests. skin_max is the most it may grow before a rebuild.
  double skin = 0, skin_max = 0;
  // The cells holding every particle within `radius` of a cell's particles are
  // those within radius + 2 skin of it (both ends may sit skin outside their cells).
  double walk(double radius) const { return radius + 2 * skin; }
  bool reach_valid = false;  // hmax and reach describe the current supports (set_hmax, grow_hmax)

  // Build for particles at pos with cells no narrower than min_width.
  void build(const Vec3Array& pos, int dim, const double* box, double min_width);
  // The cells per axis build() makes for these arguments.
  static void grid(int dim, const double* box, double min_width, int* ncell);
  // The cells in Morton (Z-curve) order: neighbouring cells are mostly close in
  // this order along every axis, not only along x, so walking cells (and storing
  // particles) in it keeps a pass's working set in cache.
  std::vector<int64_t> morton;
  int morton_shape[3] = {0, 0, 0};  // the grid morton was made for
  // The particles in Morton order of their cells (a permutation for Particles::permute).
  Permutation order() const;
  // Where index order breaks the Morton order of cells: consecutive particles
  // whose cells come in the wrong order (0 right after a sort).
  int64_t order_breaks() const;
  // The same cells after the particles were reordered by order(): no positions
  // need binning again.
  void renumber_sorted();
  // Record each cell's largest support radius, and from it how far the supports
  // around each cell reach (for mark_density_needs), allowing for skin_max; call after build.
  void set_hmax(const ScalarArray& fball);
  // Raise hmax (and reach) for the listed particles whose fBall grew since set_hmax.
  void grow_hmax(const ScalarArray& fball, const std::vector<uint32_t>& changed);

  // f[c] = the largest f over the cells within `reach` cells of c along every axis
  // (periodic; an axis shorter than the block is covered whole, each cell once):
  // a maximum filter over (2 reach + 1)^dim blocks, one axis at a time.
  template <typename T>
  void max_filter(std::vector<T>& f, int reach) const;

  int64_t ncells() const { return (int64_t)ncell[0] * ncell[1] * ncell[2]; }
  int64_t cell_index(int cx, int cy, int cz) const { return ((int64_t)cz * ncell[1] + cy) * ncell[0] + cx; }
  // The grid coordinates of cell c (the inverse of cell_index).
  void cell_coords(int64_t c, int* cc) const {
    cc[0] = (int)(c % ncell[0]);
    cc[1] = (int)((c / ncell[0]) % ncell[1]);
    cc[2] = (int)(c / ((int64_t)ncell[0] * ncell[1]));
  }
  // Grid coordinate v along an axis of n cells, wrapped into [0, n); wraps is how
  // many boxes away v lay (v = index + wraps * n).
  static int wrap_axis(int v, int n, int& wraps) {
    wraps = 0;
    while (v < 0) { v += n; --wraps; }
    while (v >= n) { v -= n; ++wraps; }
    return v;
  }
  // The cell coordinates of point x, and (if slab is given) its x slab within that cell.
  void coords_of(const double* x, int* c, int* slab = nullptr) const;
  // A cell to search and the periodic shift (a multiple of the box length per
  // axis) of the image searched.
  struct Near {
    int64_t cell;
    double shift[3];
    double lo[3], hi[3];  // the cell's extent, shifted to the image searched
  };
  // The cell images within `radius` of cell c (a cell of an axis of few cells can
  // appear at two images).
  void cells_near(const int* c, double radius, std::vector<Near>& out) const { cells_near(c, c, radius, out); }
  // The cell images within `radius` of the block of cells lo..hi (grid coordinates, inclusive).
  void cells_near(const int* lo, const int* hi, double radius, std::vector<Near>& out) const;
  // Raise reach to hmax[c] in every cell within hmax[c] + 2 skin_max of cell c.
  void spread_reach(int64_t c);
};

template <typename T>
void CellList::max_filter(std::vector<T>& f, int reach) const {
  const int64_t nc = ncells();
  std::vector<T> g(nc);
  for (int k = 0; k < dim; ++k) {
    const int64_t n = ncell[k];
    if (n == 1) continue;
    const int64_t stride = k == 0 ? 1 : (k == 1 ? ncell[0] : (int64_t)ncell[0] * ncell[1]);
    const int64_t span = std::min<int64_t>(reach, (n - 1) / 2 + 1);
#pragma omp parallel for schedule(static) if (nc > PARALLEL_MIN)
    for (int64_t c = 0; c < nc; ++c) {
      const int64_t v = (c / stride) % n, base = c - v * stride;
      T m = f[c];
      for (int64_t o = 1; o <= span; ++o)
        m = std::max({m, f[base + ((v + o) % n) * stride], f[base + ((v + n - o) % n) * stride]});
      g[c] = m;
    }
    f.swap(g);
  }
}

// The largest value(i) over the particles listed in cell c with keep(i) (0 if none).
template <typename Keep, typename Value>
double cell_max(const CellList& cells, int64_t c, Keep keep, Value value) {
  double m = 0.0;
  for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
    const int64_t i = cells.index[q];
    if (keep(i)) m = std::max(m, value(i));
  }
  return m;
}

// The cells holding a particle of `list`, each once, in Morton order (all of
// them when the list is every particle).
inline std::vector<int64_t> cells_of(const std::vector<uint32_t>& list, const CellList& cells) {
  if ((int64_t)list.size() == (int64_t)cells.cell_of.size()) return cells.morton;
  std::vector<uint8_t> seen(cells.ncells(), 0);
  for (uint32_t i : list) seen[cells.cell_of[i]] = 1;
  std::vector<int64_t> out;
  for (int64_t c : cells.morton)
    if (seen[c]) out.push_back(c);
  return out;
}

// The minimum image of a difference d along an axis of length L (|d| < 3L/2):
// a shift, not rounding, which is exact and cheaper; as selects, it vectorises.
// On any lane type (simd/lanes.hpp).
template <typename T>
inline T min_image(T d, double L) {
  const double half = 0.5 * L;
  return select(d > half, d - L, select(d < -half, d + L, d));
}

// Minimum-image separation along each periodic axis (positions inside the box).
// Exactly antisymmetric in i, j.
inline void separation(const double* xi, const double* xj, const double* box, int dim, double* d) {
  for (int k = 0; k < 3; ++k) d[k] = k < dim ? min_image(xi[k] - xj[k], box[k]) : 0.0;
}

// |d|^2, the one expression every neighbour test uses, so a pair is inside or
// outside a support the same way in every pass (the build never fuses
// multiply-adds: -ffp-contract=off).
inline double norm2(const double* d) { return d[0] * d[0] + d[1] * d[1] + d[2] * d[2]; }

}  // namespace sph
