#include "forces.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "neighbours.hpp"
#include "sph_iact.hpp"

namespace sph {

// Per-particle kernel factors, computed once per force pass, not once per pair.
struct KernelFactors {
  std::vector<double> iH, gradC;
};

static inline ParticleView view_of(const Particles& p, const KernelFactors& f, int64_t i) {
  return {&p.vpred(i, 0), p.mass[i], p.rho[i], p.fball[i], p.omega[i], p.pressure[i], p.sound[i], p.u[i],
          p.balsara[i], f.iH[i], f.gradC[i]};
}

void build_scatter(Particles& p, const Config& cfg) {
  const int64_t n = p.size();
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> found;
#pragma omp parallel if (n > PARALLEL_MIN)
  {
#ifdef _OPENMP
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
#else
    const int nt = 1, t = 0;
#endif
#pragma omp single
    found.resize(nt);
    std::vector<std::pair<uint32_t, uint32_t>>& mine = found[t];
#pragma omp for schedule(dynamic, 256)
    for (int64_t j = 0; j < n; ++j) {
      if (!p.needs_density[j]) continue;
      for (uint32_t i : p.gather[j]) {
        if (i == j || !p.active[i]) continue;
        double d[3];
        separation(&p.pos(i, 0), &p.pos(j, 0), cfg.box, cfg.dim, d);
        const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (r >= p.fball[i]) mine.push_back({i, (uint32_t)j});  // j sees i, i does not see j
      }
    }
  }
  std::vector<std::pair<uint32_t, uint32_t>> all;
  for (auto& f : found) all.insert(all.end(), f.begin(), f.end());
  std::sort(all.begin(), all.end());  // deterministic whatever the thread count
  p.scatter_start.assign(n + 1, 0);
  for (const auto& e : all) p.scatter_start[e.first + 1]++;
  for (int64_t i = 0; i < n; ++i) p.scatter_start[i + 1] += p.scatter_start[i];
  p.scatter.resize(all.size());
  for (size_t k = 0; k < all.size(); ++k) p.scatter[k] = all[k].second;
}

ForceResult compute_forces(Particles& p, const Kernel& K, const Config& cfg, const IdealGas& eos,
                           std::vector<int>& max_nb_rung) {
  const int64_t n = p.size();
  const PairSettings s{cfg.alpha, cfg.beta, cfg.conductivity, cfg.balsara, cfg.isentropic, cfg.pkdgrav_steps};
  max_nb_rung.assign(n, 0);
  int64_t interactions = 0, updates = 0;
  build_scatter(p, cfg);
  KernelFactors kf;
  kf.iH.resize(n);
  kf.gradC.resize(n);
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) {
    kf.iH[i] = 1.0 / p.fball[i];
    kf.gradC[i] = K.norm * K.inv_pow(p.fball[i]) * kf.iH[i];
  }
#pragma omp parallel reduction(+ : interactions, updates) if (n > PARALLEL_MIN)
  {
#pragma omp for schedule(dynamic, 64)
    for (int64_t i = 0; i < n; ++i) {
      if (!p.active[i]) continue;
      const ParticleView a = view_of(p, kf, i);
      const double Hi = p.fball[i];
      double ax = 0, ay = 0, az = 0, du = 0;
      double max_signal = (1.0 + 0.6 * cfg.alpha) * a.c;
      int nb_rung = 0;
      int64_t count = 0;
      auto pair = [&](int64_t j) {
        double d[3];
        separation(&p.pos(i, 0), &p.pos(j, 0), cfg.box, cfg.dim, d);
        const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (r == 0.0) return;  // coincident particles exert no pair force
        const PairResult pr = interact(K, a, view_of(p, kf, j), d, r, s);
        ax += pr.acc_coef * d[0];
        ay += pr.acc_coef * d[1];
        az += pr.acc_coef * d[2];
        du += pr.du;
        max_signal = std::max(max_signal, pr.signal);
        nb_rung = std::max(nb_rung, (int)p.rung[j]);
        ++count;
      };
      for (uint32_t j : p.gather[i])
        if (j != i) pair(j);
      for (int64_t k = p.scatter_start[i]; k < p.scatter_start[i + 1]; ++k) pair(p.scatter[k]);
      p.acc(i, 0) = ax; p.acc(i, 1) = ay; p.acc(i, 2) = az;
      p.dent[i] = eos.dent_from_du(du, p.rho[i]);
      const double half = 0.5 * Hi;  // pkdgrav3 uses fBall/2 in both criteria
      p.dt_courant[i] = max_signal > 0 ? cfg.eta_courant * half / max_signal
                                       : std::numeric_limits<double>::infinity();
      const double amag = std::sqrt(ax * ax + ay * ay + az * az);
      p.dt_accel[i] = amag > 0 ? cfg.eta_accel * std::sqrt(half / amag)
                               : std::numeric_limits<double>::infinity();
      max_nb_rung[i] = nb_rung;
      interactions += count;
      ++updates;
    }
  }
  return {interactions, updates};
}

}  // namespace sph
