#include "passes/density.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "hydro/iact.hpp"
#include "integrate/drift.hpp"
#include "neighbours/cell_batch.hpp"
#include "neighbours/walk.hpp"
#include "parallel.hpp"

namespace sph {

void guess_fball(Particles& p, const Config& cfg) {
  double volume = 1.0;
  for (int k = 0; k < cfg.dim; ++k) volume *= cfg.box[k];
  const double number_density = p.size() / volume;
  const double H0 = std::pow(cfg.n_smooth / (ball_volume(cfg.dim, 1.0) * number_density), 1.0 / cfg.dim);
  for (int64_t i = 0; i < p.size(); ++i)
    if (!(p.fball[i] > 0)) p.fball[i] = H0;
}

namespace {

// Interleaved partial sums of the per-particle loops (vector width of AVX-512 doubles).
constexpr int LANES = 8;

// The cells of `todo` (in Morton order) cut into runs that share one aligned
// 2x2x2 block of the grid (2 or 2x2 in 1D and 2D): such cells are consecutive in
// Morton order. Each run's batch is built once for all its cells.
struct Block {
  int64_t begin, end;  // into todo
  int lo[3], hi[3];    // the grid box of its cells
};

std::vector<Block> blocks_of(const std::vector<int64_t>& todo, const CellList& cells) {
  std::vector<Block> out;
  // Only along axes of many cells: on an axis of few cells a block two wide spans
  // most of it, and its batch, searched by every cell of the block, nearly the box.
  int side[3];
  for (int k = 0; k < 3; ++k) side[k] = cells.ncell[k] >= 8 ? 2 : 1;
  int key[3] = {-1, -1, -1};
  for (int64_t t = 0; t < (int64_t)todo.size(); ++t) {
    int cc[3];
    cells.cell_coords(todo[t], cc);
    if (out.empty() || cc[0] / side[0] != key[0] || cc[1] / side[1] != key[1] || cc[2] / side[2] != key[2]) {
      for (int k = 0; k < 3; ++k) key[k] = cc[k] / side[k];
      out.push_back({t, t, {cc[0], cc[1], cc[2]}, {cc[0], cc[1], cc[2]}});
    }
    Block& b = out.back();
    b.end = t + 1;
    for (int k = 0; k < 3; ++k) { b.lo[k] = std::min(b.lo[k], cc[k]); b.hi[k] = std::max(b.hi[k], cc[k]); }
  }
  return out;
}

double half_min_box(const Config& cfg) {
  double m = cfg.box[0];
  for (int k = 1; k < cfg.dim; ++k) m = std::min(m, cfg.box[k]);
  return 0.5 * m;
}

// One thread's buffers: the batch around the current cell and one particle's
// candidates (structure of arrays, sized to the batch), with the kernel values
// of the last Newton pass kept for the density sums.
struct Scratch {
  CellBatch batch;
  NeighbourScratch walk;  // for a search beyond the batch
  std::vector<uint32_t> k, j;
  std::vector<double> dx, dy, dz, r2, r, w, dw;
  int64_t n = 0;    // candidates
  double R = 0;     // they are every particle within R
  int group = -1;   // the batch group of the particle being solved, or -1
  void reserve(int64_t m) {
    if ((int64_t)k.size() >= m) return;
    m = std::max<int64_t>(m, 2 * (int64_t)k.size());
    for (auto* a : {&k, &j}) a->resize(m);
    for (auto* a : {&dx, &dy, &dz, &r2, &r, &w, &dw}) a->resize(m);
  }
};

struct Solver {
  Particles& p;
  NeighbourLists& nb;
  const CellList& cells;
  const Kernel& K;
  const Config& cfg;
  const IdealGas& eos;
  double H_cap;
  bool all_listed;  // density_list holds every particle
  Drift* drift;     // cells not yet drifted to now, or null

  // Candidates of particle i within R: selected from the cell's batch when it
  // covers R, else found by a walk of the cell list (a support grown past it).
  void gather(int64_t i, double R, Scratch& s) const {
    s.R = R;
    const double* xi = &p.pos(i, 0);
    if (R <= s.batch.radius) {
      s.reserve(s.batch.size() + LANES);  // select writes up to 8 past its last hit; padding
      if (s.group >= 0 && R <= s.batch.groups[s.group].R) {
        s.n = s.batch.select_group(s.batch.groups[s.group], xi, R, s.j.data(), s.dx.data(), s.dy.data(),
                                   s.dz.data(), s.r2.data());
      } else {
        s.n = s.batch.select(xi, R, cfg.dim, s.k.data(), s.dx.data(), s.dy.data(), s.dz.data(),
                             s.r2.data(), cfg.simd);
        for (int64_t c = 0; c < s.n; ++c) s.j[c] = s.batch.j[s.k[c]];
      }
    } else {
      s.n = 0;
      if (drift) drift->catch_up_walk(p, cells, i, R);
      for_each_neighbour(cells, p.pos, i, R, s.walk, [&](int64_t j, const double* d, double r2) {
        s.reserve(s.n + LANES);
        s.j[s.n] = (uint32_t)j; s.dx[s.n] = d[0]; s.dy[s.n] = d[1]; s.dz[s.n] = d[2]; s.r2[s.n] = r2;
        ++s.n;
      });
    }
    for (int64_t c = 0; c < s.n; ++c) s.r[c] = std::sqrt(s.r2[c]);
    // Pad to whole lanes with entries outside every support (they add exact zeros).
    for (int64_t c = s.n; c < padded(s.n); ++c) {
      s.r2[c] = s.r[c] = std::numeric_limits<double>::infinity();
      s.j[c] = (uint32_t)i;
      s.dx[c] = s.dy[c] = s.dz[c] = 0.0;
    }
  }

  static int64_t padded(int64_t n) { return (n + LANES - 1) / LANES * LANES; }

  // Supports change little between steps: the first search reaches a little
  // beyond the old H; the solve searches again if H grows past it. Every
  // candidate costs its selection and each Newton pass's kernel sum: 2 % beyond
  // took 0.94 of 10 %'s time on the 3D tube and 0.86 on a 32^3 blast (whose
  // particles mostly keep their H); at 0 % every support grown by round-off
  // searched twice, and the tube took 2.5x as long.
  static constexpr double FIRST_REACH = 1.02;
  double first_radius(int64_t i) const { return std::min(FIRST_REACH * std::min(p.fball[i], H_cap), H_cap); }

  // sum_j w and sum_j (d w + q dw/dq) over the candidates inside H; w, dw kept.
  // Sums run in LANES interleaved partial sums (a fixed order, so the result does
  // not depend on threads) that the compiler keeps in vector registers.
  template <int KT>
  void kernel_sums(double H, Scratch& s, double& sw, double& sdq, int64_t& count) const {
    const double iH = 1.0 / H, dim = cfg.dim, H2 = H * H;
    double swl[LANES] = {}, sdl[LANES] = {};
    int64_t cl[LANES] = {};
    const double* r2 = s.r2.data();
    const double* r = s.r.data();
    double* ws = s.w.data();
    double* dws = s.dw.data();
    const int64_t np = padded(s.n);
    for (int64_t c0 = 0; c0 < np; c0 += LANES) {
#pragma omp simd
      for (int l = 0; l < LANES; ++l) {
        const int64_t c = c0 + l;
        const bool in = r2[c] < H2;  // the membership test of every list: r^2 < H^2
        const double q = kernel_q(in, r[c], iH);
        double w, dw;
        kernel_w_dw<KT>(q, w, dw);  // zero at q >= 1
        swl[l] += w;
        sdl[l] += kernel_dH_term(dim, q, w, dw);
        cl[l] += in;
        ws[c] = w;
        dws[c] = dw;
      }
    }
    sw = sdq = 0.0;
    count = 0;
    for (int l = 0; l < LANES; ++l) { sw += swl[l]; sdq += sdl[l]; count += cl[l]; }
  }

  // Solve H, then rho, Omega, div v and |curl v| of particle i.
  template <int KT>
  void solve(int64_t i, Scratch& s, int64_t& interactions, int& max_iter, int64_t& failed,
             std::string& failure) const {
    const int dim = cfg.dim;
    const double Ns = cfg.n_smooth;
    const double H_marked = p.fball[i];  // the support mark_density_needs searched with
    double H = std::min(p.fball[i], H_cap);
    gather(i, first_radius(i), s);
    double lo = 0.0, hi = 0.0;  // bracket: f(lo) < 0 < f(hi) once set (0 = unset)
    bool too_large = false, converged = false;
    double sw = 0, sdq = 0;
    int64_t count = 0;
    int it = 0;
    for (; it < 200; ++it) {
      // The H-dependent factors are taken out of the sums; the kernel values of
      // the pass that converges are the ones the density sums use.
      kernel_sums<KT>(H, s, sw, sdq, count);
      const double C = K.norm * K.inv_pow(H), iH = 1.0 / H;
      const double sum_w = C * sw, sum_dw = -C * iH * sdq;
      const double V = ball_volume(dim, H);
      const double f = V * sum_w - Ns;
      if (std::fabs(f) <= cfg.density_tol * Ns) { converged = true; break; }
      if (f < 0) lo = H; else hi = H;
      const double df = dim * V / H * sum_w + V * sum_dw;
      double Hn = df > 0 ? H - f / df : (f < 0 ? 1.5 * H : 0.5 * H);
      Hn = std::min(std::max(Hn, 0.5 * H), 1.5 * H);
      if (lo > 0 && hi > 0 && (Hn <= lo || Hn >= hi)) Hn = 0.5 * (lo + hi);
      if (Hn >= H_cap) {
        if (H >= H_cap) { too_large = true; H = H_cap; break; }
        Hn = H_cap;
      }
      if (Hn > s.R) gather(i, std::min(1.25 * Hn, H_cap), s);
      H = Hn;
    }
    max_iter = std::max(max_iter, it);
    if (!converged && !too_large) {
#pragma omp critical
      {
        if (failed < 0) {
          failed = i;
          std::ostringstream os;
          os << "smoothing-length solve did not converge (fball " << H << ", " << s.n << " candidates"
             << (H < 1e-6 * s.R ? "; more particles coincide than nSmooth allows" : "") << ")";
          failure = os.str();
        }
      }
    }
    if (too_large && H_cap < cfg.ball_size_limit) {
#pragma omp critical
      {
        if (failed < 0) {
          failed = i;
          std::ostringstream os;
          os << "needs a kernel support (fball " << H
             << ") of half the box or more; the box holds too few particles for nSmooth " << Ns;
          failure = os.str();
        }
      }
    }
    if (!converged) kernel_sums<KT>(H, s, sw, sdq, count);  // the kernel values at the final H
    p.fball[i] = H;
    // Density, grad-h term, velocity divergence and curl from the kept kernel values.
    const double iH = 1.0 / H;
    const double* vi = &p.vpred(i, 0);
    DensitySums<> sums;
    const double H2 = H * H;
    {
      // Appended to this thread's arena, branch-free: whether r^2 < H^2 is unpredictable.
      const int t = thread_index();
      std::vector<uint32_t>& arena = nb.arena[t];
      const int64_t start = (int64_t)arena.size();
      arena.resize(start + s.n);
      uint32_t* out = arena.data() + start;
      int64_t m = 0;
      for (int64_t c = 0; c < s.n; ++c) {
        out[m] = s.j[c];
        m += s.r2[c] < H2;
      }
      arena.resize(start + m);
      // Only an active particle's list grown past the marked support can hold
      // particles outside density_list (the marking tests r^2 < H^2 as the list does).
      // (None can when every particle is: a full step.)
      if (H > H_marked && p.active[i] && !all_listed)
        for (int64_t c = 0; c < m; ++c)
          if (!p.needs_density[out[c]]) nb.unmarked[t].push_back(out[c]);
      nb.list_start[i] = start;
      nb.list_size[i] = (uint32_t)m;
      nb.list_owner[i] = (uint16_t)t;
    }
    {
      // w and dw are zero outside H (and on the padding), so every term there is 0.
      double l_rho[LANES] = {}, l_drho[LANES] = {}, l_dv[LANES] = {}, l_c0[LANES] = {}, l_c1[LANES] = {},
             l_c2[LANES] = {};
      const double* mass = p.mass.data();
      const double* vp = p.vpred.data();
      const int64_t np = padded(s.n);
      for (int64_t c0 = 0; c0 < np; c0 += LANES) {
#pragma omp simd
        for (int l = 0; l < LANES; ++l) {
          const int64_t c = c0 + l;
          const uint32_t j = s.j[c];
          const DensitySums<double> t =
              density_pair(dim, mass[j], s.w[c], s.dw[c], s.r[c], s.r2[c] < H2, iH, s.dx[c], s.dy[c], s.dz[c],
                           vp[3 * j] - vi[0], vp[3 * j + 1] - vi[1], vp[3 * j + 2] - vi[2]);
          l_rho[l] += t.rho;
          l_drho[l] += t.drho;
          l_dv[l] += t.divv;
          l_c0[l] += t.curl[0];
          l_c1[l] += t.curl[1];
          l_c2[l] += t.curl[2];
        }
      }
      for (int l = 0; l < LANES; ++l) {
        sums.rho += l_rho[l]; sums.drho += l_drho[l]; sums.divv += l_dv[l];
        sums.curl[0] += l_c0[l]; sums.curl[1] += l_c1[l]; sums.curl[2] += l_c2[l];
      }
    }
    interactions += count;
    finish_density(p, eos, i, sums, H, K.norm * K.inv_pow(H), dim, too_large);
  }

  template <int KT>
  DensityResult run() const {
    const std::vector<int64_t> todo = cells_of(p.density_list, cells);
    const std::vector<Block> blocks = blocks_of(todo, cells);
    const int64_t nblocks = (int64_t)blocks.size();
    int64_t interactions = 0, failed = -1;
    int max_iter = 0;
    std::string failure;
    auto needs = [&](int64_t i) { return p.needs_density[i] != 0; };
    // One batch for each block: within the largest first search radius of its particles.
    std::vector<double> block_R(nblocks, 0.0);
#pragma omp parallel for schedule(static) if (nblocks > 64)
    for (int64_t b = 0; b < nblocks; ++b)
      for (int64_t t = blocks[b].begin; t < blocks[b].end; ++t)
        block_R[b] = std::max(block_R[b], cell_max(cells, todo[t], needs, [&](int64_t i) { return first_radius(i); }));
    if (drift) {  // the cells the batches copy, drifted to now
      for (int64_t b = 0; b < nblocks; ++b)
        if (block_R[b] > 0.0) drift->need(cells, blocks[b].lo, blocks[b].hi, block_R[b]);
      drift->catch_up_needed(p, cells);
    }
#pragma omp parallel reduction(+ : interactions) reduction(max : max_iter) if ((int64_t)p.density_list.size() > PARALLEL_MIN)
    {
#pragma omp single
      nb.start_lists(thread_count());
      Scratch s;
#pragma omp for schedule(dynamic, 1)
      for (int64_t b = 0; b < nblocks; ++b) {
        const Block& block = blocks[b];
        const double R = block_R[b];
        if (R == 0.0) continue;
        s.batch.build(cells, p.pos, block.lo, block.hi, R);
        for (int64_t t = block.begin; t < block.end; ++t) {
          const int64_t c = todo[t];
          s.batch.focus(cells, c);
          // The scalar reference (simd off) searches the whole batch for every particle.
          const bool grouped = cfg.simd && s.batch.make_groups(cells, p.pos, c, needs,
                                                               [&](int64_t i) { return first_radius(i); });
          for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
            const int64_t i = cells.index[q];
            if (!p.needs_density[i]) continue;
            s.group = grouped ? s.batch.group_of[q - cells.start[c]] : -1;
            solve<KT>(i, s, interactions, max_iter, failed, failure);
          }
        }
      }
    }
    DensityResult res;
    res.interactions = interactions;
    res.max_iterations = max_iter;
    res.failed = failed;
    res.failure = failure;
    return res;
  }
};

}  // namespace

DensityResult compute_density(Particles& p, NeighbourLists& nb, const CellList& cells, const Kernel& K, const Config& cfg,
                              const IdealGas& eos, Drift* drift) {
  // The minimum image is exact only for supports shorter than half the box.
  const double H_cap = std::min(cfg.ball_size_limit, half_min_box(cfg) * (1.0 - 1e-12));
  const Solver solver{p, nb, cells, K, cfg, eos, H_cap, (int64_t)p.density_list.size() == p.size(), drift};
  return with_kernel_type(K.type, [&](auto kt) { return solver.run<decltype(kt)::value>(); });
}

}  // namespace sph
