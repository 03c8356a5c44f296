#include "neighbours/cells.hpp"

#include "parallel.hpp"

#include <algorithm>

namespace sph {

namespace {

// The bits of v spread to every third position (v < 2^21).
uint64_t spread3(uint64_t v) {
  uint64_t x = v & 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

}  // namespace

void CellList::coords_of(const double* x, int* c, int* slab) const {
  for (int k = 0; k < 3; ++k) {
    if (k >= dim) { c[k] = 0; continue; }
    const double t = (x[k] / box[k] + 0.5) * ncell[k], below = std::floor(t);
    int ck = (int)below;
    if (k == 0 && slab) *slab = std::min(std::max((int)((t - below) * XBINS), 0), XBINS - 1);
    // Round-off at the upper edge: x = L/2 - eps can land in cell n.
    if (ck < 0) ck += ncell[k];
    if (ck >= ncell[k]) ck -= ncell[k];
    c[k] = std::min(std::max(ck, 0), ncell[k] - 1);
  }
}

void CellList::grid(int dim, const double* box, double min_width, int* ncell) {
  for (int k = 0; k < 3; ++k) {
    const int n = k < dim && min_width > 0 ? (int)std::floor(box[k] / min_width) : 1;
    // Capped, so huge particle counts in tiny radii do not allocate absurd grids.
    ncell[k] = std::max(1, std::min(n, 1024));
  }
}

void CellList::build(const Vec3Array& pos, int dim_, const double* box_, double min_width) {
  dim = dim_;
  grid(dim, box_, min_width, ncell);
  for (int k = 0; k < 3; ++k) {
    box[k] = box_[k];
    width[k] = box[k] / ncell[k];
  }
  skin = 0;
  reach_valid = false;
  const int64_t n = pos.rows();
  const int64_t nc = ncells();
  if ((int64_t)morton.size() != nc || morton_shape[0] != ncell[0] || morton_shape[1] != ncell[1] ||
      morton_shape[2] != ncell[2]) {
    std::vector<std::pair<uint64_t, int64_t>> keyed(nc);
    for (int64_t c = 0; c < nc; ++c) {
      int cc[3];
      cell_coords(c, cc);
      keyed[c] = {spread3(cc[0]) | spread3(cc[1]) << 1 | spread3(cc[2]) << 2, c};
    }
    std::sort(keyed.begin(), keyed.end());
    morton.resize(nc);
    for (int64_t k = 0; k < nc; ++k) morton[k] = keyed[k].second;
    for (int k = 0; k < 3; ++k) morton_shape[k] = ncell[k];
  }
  cell_of.resize(n);
  // Sorted by (cell, x slab), each group in particle order (a counting sort).
  std::vector<uint8_t> slab(n);
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) {
    int c[3], sb;
    coords_of(&pos(i, 0), c, &sb);
    cell_of[i] = (uint32_t)cell_index(c[0], c[1], c[2]);
    slab[i] = (uint8_t)sb;
  }
  const int64_t nsub = nc * XBINS;
  sub_start.resize(nsub + 1);
  index.resize(n);
  // In parallel: each thread counts its range of particles per (cell, slab) and
  // fills its runs: every group in particle order, whatever the threads.
  std::vector<std::vector<int64_t>> at_of;  // per thread: its count per slab, then where its next goes
  std::vector<int64_t> part;                // particles per thread's range of slabs
#pragma omp parallel if (n > PARALLEL_MIN)
  {
    const int nt = thread_count(), t = thread_index();
#pragma omp single
    {
      at_of.resize(nt);
      part.assign(nt + 1, 0);
    }
    std::vector<int64_t>& mine = at_of[t];
    mine.assign(nsub, 0);
    const int64_t lo = n * t / nt, hi = n * (t + 1) / nt;
    for (int64_t i = lo; i < hi; ++i) ++mine[(int64_t)cell_of[i] * XBINS + slab[i]];
    bin_offsets(at_of, part, nsub, sub_start.data());
    for (int64_t i = lo; i < hi; ++i) index[mine[(int64_t)cell_of[i] * XBINS + slab[i]]++] = (uint32_t)i;
  }
  start.resize(nc + 1);
  for (int64_t c = 0; c <= nc; ++c) start[c] = sub_start[c * XBINS];
}

Permutation CellList::order() const {
  Permutation perm;
  perm.reserve(index.size());
  for (int64_t c : morton) perm.insert(perm.end(), index.begin() + start[c], index.begin() + start[c + 1]);
  return perm;
}

int64_t CellList::order_breaks() const {
  const int64_t nc = ncells(), n = (int64_t)cell_of.size();
  std::vector<int64_t> rank(nc);
  for (int64_t k = 0; k < nc; ++k) rank[morton[k]] = k;
  int64_t breaks = 0;
#pragma omp parallel for schedule(static) reduction(+ : breaks) if (n > PARALLEL_MIN)
  for (int64_t i = 1; i < n; ++i) breaks += rank[cell_of[i]] < rank[cell_of[i - 1]];
  return breaks;
}

void CellList::renumber_sorted() {
  // Cell by cell in Morton order, the particles now hold consecutive slots.
  int64_t slot = 0;
  for (int64_t c : morton)
    for (int64_t s = start[c]; s < start[c + 1]; ++s) {
      index[s] = (uint32_t)slot;
      cell_of[slot] = (uint32_t)c;
      ++slot;
    }
}

void CellList::set_hmax(const ScalarArray& fball) {
  reach_valid = true;
  const int64_t nc = ncells();
  hmax.assign(nc, 0.0);
  for (int64_t i = 0; i < (int64_t)cell_of.size(); ++i) hmax[cell_of[i]] = std::max(hmax[cell_of[i]], fball[i]);
  // A cell's supports reach every cell within its hmax: spread the maximum there,
  // so a search for the supports around a cell looks as far as they need, not as
  // far as the largest support anywhere (a hot Sedov centre, the thin side of a tube).
  // Most supports reach only the cells one or two away: maximum filters over
  // 3x3x3 and 5x5x5 blocks, one axis at a time; the few that reach further are
  // spread cell by cell.
  double wmin = width[0];
  for (int k = 1; k < dim; ++k) wmin = std::min(wmin, width[k]);
  std::vector<int64_t> far;
  std::vector<double> level[2];
  for (int L = 0; L < 2; ++L) level[L].assign(nc, 0.0);
  // A support listed in a cell reaches from anywhere within skin of it, to
  // particles up to skin from theirs: 2 skin_max beyond its radius.
  const double margin = 2 * skin_max;
  for (int64_t c = 0; c < nc; ++c) {
    if (hmax[c] + margin <= wmin) level[0][c] = hmax[c];
    else if (hmax[c] + margin <= 2 * wmin) level[1][c] = hmax[c];
    else far.push_back(c);
  }
  for (int L = 0; L < 2; ++L) max_filter(level[L], L + 1);
  reach.resize(nc);
  for (int64_t c = 0; c < nc; ++c) reach[c] = std::max(level[0][c], level[1][c]);
  for (int64_t c : far) spread_reach(c);
}

void CellList::spread_reach(int64_t c) {
  // The cells cells_near(c, hmax[c] + 2 skin_max) lists, by their wrapped
  // indices alone (no images or extents are needed to raise a maximum).
  int cc[3];
  cell_coords(c, cc);
  const double radius = hmax[c] + 2 * skin_max;
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    const int r = k < dim ? (int)std::ceil(radius / width[k]) : 0;
    lo[k] = cc[k] - r;
    hi[k] = cc[k] + r;
  }
  const double h = hmax[c];
  int wraps;
  for (int z = lo[2]; z <= hi[2]; ++z) {
    const int wz = wrap_axis(z, ncell[2], wraps);
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const int64_t row = cell_index(0, wrap_axis(y, ncell[1], wraps), wz);
      for (int x = lo[0]; x <= hi[0]; ++x) {
        double& r = reach[row + wrap_axis(x, ncell[0], wraps)];
        r = std::max(r, h);
      }
    }
  }
}

void CellList::grow_hmax(const ScalarArray& fball, const std::vector<uint32_t>& changed) {
  if (!reach_valid) return;
  for (uint32_t i : changed) {
    const int64_t c = cell_of[i];
    if (fball[i] <= hmax[c]) continue;
    hmax[c] = fball[i];
    spread_reach(c);
  }
}

void CellList::cells_near(const int* c_lo, const int* c_hi, double radius, std::vector<Near>& out) const {
  // Per axis: the wrapped cell index, the periodic shift and the shifted extent
  // of every cell in range; the cells are their combinations.
  struct Axis { int idx; double shift, lo; };
  thread_local std::vector<Axis> axes[3];
  for (int k = 0; k < 3; ++k) {
    const int n = ncell[k];
    const int reach = k < dim ? (int)std::ceil(radius / width[k]) : 0;
    axes[k].clear();
    for (int v = c_lo[k] - reach; v <= c_hi[k] + reach; ++v) {
      int wraps;
      const int idx = wrap_axis(v, n, wraps);
      // The particles of cell idx seen from the block sit wraps boxes away.
      const double shift = wraps * box[k];
      axes[k].push_back({idx, shift, -0.5 * box[k] + idx * width[k] + shift});
    }
  }
  out.clear();
  Near nc;
  for (const Axis& az : axes[2]) {
    for (const Axis& ay : axes[1]) {
      for (const Axis& ax : axes[0]) {
        nc.cell = cell_index(ax.idx, ay.idx, az.idx);
        nc.shift[0] = ax.shift; nc.shift[1] = ay.shift; nc.shift[2] = az.shift;
        nc.lo[0] = ax.lo; nc.lo[1] = ay.lo; nc.lo[2] = az.lo;
        nc.hi[0] = ax.lo + width[0]; nc.hi[1] = ay.lo + width[1]; nc.hi[2] = az.lo + width[2];
        out.push_back(nc);
      }
    }
  }
}

}  // namespace sph
