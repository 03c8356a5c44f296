#include "integrate/drift.hpp"
#include "parallel.hpp"

#include <algorithm>
#include <cmath>

namespace sph {

void Drift::add(double dt, const CellList& cells) {
  if (dts_.empty()) done_.assign(cells.ncells(), 0);
  dts_.push_back(dt);
}

void drift_particle(Particles& p, int64_t i, const double* dts, int m, int dim) {
  double* x = &p.pos(i, 0);
  double* vp = &p.vpred(i, 0);
  const double* v = &p.vel(i, 0);
  const double* a = &p.acc(i, 0);
  if (dim == 3) {
    // In locals: the owed substeps' additions chain in registers, not through memory.
    double x0 = x[0], x1 = x[1], x2 = x[2], p0 = vp[0], p1 = vp[1], p2 = vp[2], e = p.thermal_pred[i];
    const double v0 = v[0], v1 = v[1], v2 = v[2], a0 = a[0], a1 = a[1], a2 = a[2], de = p.dthermal[i];
    for (int s = 0; s < m; ++s) {
      const double dt = dts[s];
      x0 += v0 * dt; x1 += v1 * dt; x2 += v2 * dt;
      p0 += a0 * dt; p1 += a1 * dt; p2 += a2 * dt;
      e += de * dt;
    }
    x[0] = x0; x[1] = x1; x[2] = x2; vp[0] = p0; vp[1] = p1; vp[2] = p2;
    p.thermal_pred[i] = e;
    return;
  }
  for (int s = 0; s < m; ++s) {  // only the first dim axes (x + 0 dt would turn a -0 into +0)
    const double dt = dts[s];
    for (int k = 0; k < dim; ++k) {
      x[k] += v[k] * dt;
      vp[k] += a[k] * dt;
    }
    p.thermal_pred[i] += p.dthermal[i] * dt;
  }
}

void drift_range(Particles& p, int64_t first, int64_t count, const double* dts, int m, int dim) {
  if (dim != 3) {
    for (int64_t i = first; i < first + count; ++i) drift_particle(p, i, dts, m, dim);
    return;
  }
  // The rows of consecutive particles are flat arrays: loops over them vectorise,
  // and each element still gets its additions in substep order.
  double* __restrict x = &p.pos(first, 0);
  double* __restrict vp = &p.vpred(first, 0);
  double* __restrict e = &p.thermal_pred[first];
  const double* __restrict v = &p.vel(first, 0);
  const double* __restrict a = &p.acc(first, 0);
  const double* __restrict de = &p.dthermal[first];
  for (int s = 0; s < m; ++s) {
    const double dt = dts[s];
    for (int64_t k = 0; k < 3 * count; ++k) {
      x[k] += v[k] * dt;
      vp[k] += a[k] * dt;
    }
    for (int64_t k = 0; k < count; ++k) e[k] += de[k] * dt;
  }
}

void Drift::catch_up_cell(Particles& p, const CellList& cells, int64_t c) {
  const int32_t owed = (int32_t)dts_.size();
  if (done_[c] == owed) return;
  const double* dts = dts_.data() + done_[c];
  const int m = owed - done_[c];
  for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) drift_particle(p, cells.index[q], dts, m, cells.dim);
  done_[c] = owed;
}

void Drift::catch_up_all(Particles& p, const CellList& cells) {
  if (dts_.empty()) return;
  const int32_t owed = (int32_t)dts_.size();
  const int64_t n = p.size();
  // In index order, by runs of particles that owe the same substeps (cells are
  // mostly runs of indices), in chunks whose rows stay in cache over the substeps.
  constexpr int64_t CHUNK = 256;
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t b = 0; b < n; b += CHUNK) {
    const int64_t e = std::min(n, b + CHUNK);
    for (int64_t i = b; i < e;) {
      const int32_t from = done_[cells.cell_of[i]];
      int64_t j = i + 1;
      while (j < e && done_[cells.cell_of[j]] == from) ++j;
      if (from < owed) drift_range(p, i, j - i, dts_.data() + from, owed - from, cells.dim);
      i = j;
    }
  }
  std::fill(done_.begin(), done_.end(), owed);
}

void Drift::need(const CellList& cells, const int* lo, const int* hi, double radius) {
  if (dts_.empty()) return;
  if (needed_.size() != done_.size()) needed_.assign(done_.size(), 0);
  cells.cells_near(lo, hi, cells.walk(radius), near_);
  for (const CellList::Near& nc : near_)
    if (!needed_[nc.cell] && done_[nc.cell] != (int32_t)dts_.size()) {
      needed_[nc.cell] = 1;
      noted_.push_back(nc.cell);
    }
}

void Drift::catch_up_needed(Particles& p, const CellList& cells) {
  const int64_t m = (int64_t)noted_.size();
#pragma omp parallel for schedule(dynamic, 8) if (m > 64)
  for (int64_t k = 0; k < m; ++k) catch_up_cell(p, cells, noted_[k]);
  for (int64_t c : noted_) needed_[c] = 0;
  noted_.clear();
}

void Drift::catch_up_walk(Particles& p, const CellList& cells, int64_t i, double radius) {
  if (dts_.empty()) return;
  int c[3];
  cells.cell_coords(cells.cell_of[i], c);
#pragma omp critical(sph_drift_walk)
  {
    ++walks;
    cells.cells_near(c, cells.walk(radius), near_);
    for (const CellList::Near& nc : near_) catch_up_cell(p, cells, nc.cell);
  }
}

void CellSpeeds::invalidate(const CellList& cells) {
  const int64_t nc = cells.ncells();
  stale_.assign(nc, 1);
  v2_.assign(nc, 0.0);
  vabs_.assign(3 * nc, 0.0);
}

namespace {
// NaN wins these maxima: the half-box guard must see a NaN velocity.
double max_nan(double m, double a) { return (a > m || a != a) ? a : m; }
}  // namespace

void CellSpeeds::measure(const Particles& p, const CellList& cells, int64_t c) {
  double v2m = 0.0, am[3] = {0.0, 0.0, 0.0};
  for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
    const int64_t i = cells.index[q];
    double v2 = 0.0;
    for (int k = 0; k < cells.dim; ++k) {
      const double v = p.vel(i, k);
      v2 += v * v;  // as the skin's bound has always summed it
      am[k] = max_nan(am[k], std::fabs(v));
    }
    v2m = std::max(v2m, v2);
  }
  v2_[c] = v2m;
  for (int k = 0; k < 3; ++k) vabs_[3 * c + k] = am[k];
  stale_[c] = 0;
}

void CellSpeeds::refresh(const Particles& p, const CellList& cells) {
  const int64_t nc = cells.ncells();
  // Parallel by the particles the cells hold (a thin tube's 100 cells hold 18k),
  // in pieces of a few cells, so that few cells still split between threads.
#pragma omp parallel for schedule(dynamic, 8) if ((int64_t)cells.index.size() > PARALLEL_MIN)
  for (int64_t c = 0; c < nc; ++c)
    if (stale_[c]) measure(p, cells, c);
  v2max_ = 0.0;
  for (int k = 0; k < 3; ++k) vabs_max_[k] = 0.0;
  for (int64_t c = 0; c < nc; ++c) {
    v2max_ = std::max(v2max_, v2_[c]);
    for (int k = 0; k < 3; ++k) vabs_max_[k] = max_nan(vabs_max_[k], vabs_[3 * c + k]);
  }
}

}  // namespace sph
