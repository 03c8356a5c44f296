#include "forces.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "neighbours.hpp"
#include "sph_iact.hpp"

namespace sph {

static inline ParticleView view_of(const Particles& p, int64_t i) {
  return {&p.vpred(i, 0), p.mass[i], p.rho[i],      p.fball[i], p.omega[i],
          p.pressure[i],  p.sound[i], p.u[i], p.balsara[i]};
}

ForceResult compute_forces(Particles& p, const CellList& cells, const Kernel& K, const Config& cfg,
                           const IdealGas& eos, double max_fball, std::vector<int>& max_nb_rung) {
  const int64_t n = p.size();
  const PairSettings s{cfg.alpha, cfg.beta, cfg.conductivity, cfg.balsara, cfg.isentropic};
  max_nb_rung.assign(n, 0);
  int64_t interactions = 0, updates = 0;
#pragma omp parallel reduction(+ : interactions, updates) if (n > PARALLEL_MIN)
  {
    NeighbourScratch scratch;
#pragma omp for schedule(dynamic, 64)
    for (int64_t i = 0; i < n; ++i) {
      if (!p.active[i]) continue;
      const ParticleView a = view_of(p, i);
      const double Hi = p.fball[i];
      double ax = 0, ay = 0, az = 0, du = 0;
      double max_signal = (1.0 + 0.6 * cfg.alpha) * a.c;
      int nb_rung = 0;
      int64_t count = 0;
      for_each_neighbour<true>(cells, p.pos, i, Hi, scratch,
                         [&](int64_t j, const double* d, double r2) {
                           if (j == i) return;
                           const double Hj = p.fball[j];
                           if (r2 >= Hi * Hi && r2 >= Hj * Hj) return;
                           const double r = std::sqrt(r2);
                           if (r == 0.0) return;  // coincident particles exert no pair force
                           const PairResult pr = interact(K, a, view_of(p, j), d, r, s);
                           ax += pr.acc_coef * d[0];
                           ay += pr.acc_coef * d[1];
                           az += pr.acc_coef * d[2];
                           du += pr.du;
                           max_signal = std::max(max_signal, pr.signal);
                           nb_rung = std::max(nb_rung, (int)p.rung[j]);
                           ++count;
                         }, max_fball);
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
