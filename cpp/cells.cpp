#include "cells.hpp"

#include <algorithm>

namespace sph {

void Particles::resize(int64_t n) {
  pos.resize(n, 3); vel.resize(n, 3); acc.resize(n, 3); vpred.resize(n, 3);
  for (ScalarArray* a : {&mass, &ent, &entpred, &dent, &u, &rho, &fball, &omega, &pressure, &sound,
                         &divv, &curlv, &balsara, &dt_courant, &dt_accel})
    a->setZero(n);
  acc.setZero(); vpred.setZero();
  rung.setZero(n);
  iorder.resize(n);
  for (int64_t i = 0; i < n; ++i) iorder[i] = i;
  active.assign(n, 1); needs_density.assign(n, 1); too_large.assign(n, 0);
}

template <typename A>
static void permute_rows(A& a, const std::vector<int64_t>& perm) {
  // Copy back into the same buffer: numpy views of these arrays stay valid.
  A b(a.rows(), a.cols());
  for (size_t i = 0; i < perm.size(); ++i) b.row(i) = a.row(perm[i]);
  a = b;
}

template <typename T>
static void permute_vec(std::vector<T>& a, const std::vector<int64_t>& perm) {
  std::vector<T> b(a.size());
  for (size_t i = 0; i < perm.size(); ++i) b[i] = a[perm[i]];
  a.swap(b);
}

void Particles::permute(const std::vector<int64_t>& perm) {
  for (Vec3Array* a : {&pos, &vel, &acc, &vpred}) permute_rows(*a, perm);
  for (ScalarArray* a : {&mass, &ent, &entpred, &dent, &u, &rho, &fball, &omega, &pressure, &sound,
                         &divv, &curlv, &balsara, &dt_courant, &dt_accel})
    permute_rows(*a, perm);
  permute_rows(rung, perm);
  permute_rows(iorder, perm);
  permute_vec(active, perm); permute_vec(needs_density, perm); permute_vec(too_large, perm);
}

void CellList::coords_of(const double* x, int* c) const {
  for (int k = 0; k < 3; ++k) {
    if (k >= dim) { c[k] = 0; continue; }
    int ck = (int)std::floor((x[k] / box[k] + 0.5) * ncell[k]);
    // Round-off at the upper edge: x = L/2 - eps can land in cell n.
    if (ck < 0) ck += ncell[k];
    if (ck >= ncell[k]) ck -= ncell[k];
    c[k] = std::min(std::max(ck, 0), ncell[k] - 1);
  }
}

void CellList::build(const Vec3Array& pos, int dim_, const double* box_, double min_width) {
  dim = dim_;
  for (int k = 0; k < 3; ++k) {
    box[k] = box_[k];
    if (k < dim) {
      int n = min_width > 0 ? (int)std::floor(box[k] / min_width) : 1;
      // Cap the grid so huge particle counts in tiny radii do not allocate absurd grids.
      ncell[k] = std::max(1, std::min(n, 1024));
    } else {
      ncell[k] = 1;
    }
    width[k] = box[k] / ncell[k];
  }
  const int64_t n = pos.rows();
  const int64_t nc = ncells();
  cell_of.resize(n);
  start.assign(nc + 1, 0);
  for (int64_t i = 0; i < n; ++i) {
    int c[3];
    coords_of(&pos(i, 0), c);
    cell_of[i] = cell_index(c[0], c[1], c[2]);
    start[cell_of[i] + 1]++;
  }
  for (int64_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  index.resize(n);
  std::vector<int64_t> fill(start.begin(), start.end() - 1);
  for (int64_t i = 0; i < n; ++i) index[fill[cell_of[i]]++] = i;
}

void CellList::set_hmax(const ScalarArray& fball) {
  hmax.assign(ncells(), 0.0);
  for (int64_t i = 0; i < (int64_t)cell_of.size(); ++i) hmax[cell_of[i]] = std::max(hmax[cell_of[i]], fball[i]);
}

void CellList::cells_near(const int* c, double radius, std::vector<Near>& out) const {
  int lo[3], hi[3];
  bool full[3];
  for (int k = 0; k < 3; ++k) {
    const int reach = k < dim ? (int)std::ceil(radius / width[k]) : 0;
    full[k] = k < dim && 2 * reach + 1 >= ncell[k];
    if (full[k] || k >= dim) {  // every cell along this axis, once
      lo[k] = 0; hi[k] = ncell[k] - 1;
    } else {
      lo[k] = c[k] - reach; hi[k] = c[k] + reach;
    }
  }
  out.clear();
  Near nc;
  for (int k = 0; k < 3; ++k) nc.per_pair[k] = full[k];
  int idx[3];
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const int v[3] = {x, y, z};
        for (int k = 0; k < 3; ++k) {
          const int n = ncell[k];
          idx[k] = ((v[k] % n) + n) % n;
          // v = idx + wraps * n: the particles of cell idx seen from cell c sit wraps boxes away.
          const int wraps = (v[k] - idx[k]) / n;
          nc.shift[k] = full[k] ? 0.0 : wraps * box[k];
          nc.lo[k] = -0.5 * box[k] + idx[k] * width[k] + nc.shift[k];
          nc.hi[k] = nc.lo[k] + width[k];
        }
        nc.cell = cell_index(idx[0], idx[1], idx[2]);
        out.push_back(nc);
      }
    }
  }
}

}  // namespace sph
