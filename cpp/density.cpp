#include "density.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "neighbours.hpp"

namespace sph {

void guess_fball(Particles& p, const Config& cfg) {
  double volume = 1.0;
  for (int k = 0; k < cfg.dim; ++k) volume *= cfg.box[k];
  const double number_density = p.size() / volume;
  const double H0 = std::pow(cfg.n_smooth / (ball_volume(cfg.dim, 1.0) * number_density), 1.0 / cfg.dim);
  for (int64_t i = 0; i < p.size(); ++i)
    if (!(p.fball[i] > 0)) p.fball[i] = H0;
}

void update_thermo(Particles& p, const IdealGas& eos, int64_t i) {
  const double u = eos.u_from_ent(p.entpred[i], p.rho[i]);
  p.u[i] = u;
  p.pressure[i] = eos.pressure(p.rho[i], u);
  p.sound[i] = eos.sound_speed(u);
  // Balsara (1995) switch: ~1 in compression, ~0 in shear.
  const double adiv = std::fabs(p.divv[i]);
  p.balsara[i] = adiv / (adiv + p.curlv[i] + 1e-4 * p.sound[i] / (0.5 * p.fball[i]) + 1e-300);
}

namespace {

struct Candidate {
  int64_t j;
  double r;
  double d[3];
};

// Mass-weighted sums of one particle's density pass.
struct Sums {
  double rho = 0, drho = 0, dv = 0, cv[3] = {0, 0, 0};
  int64_t count = 0;
};

double half_min_box(const Config& cfg) {
  double m = cfg.box[0];
  for (int k = 1; k < cfg.dim; ++k) m = std::min(m, cfg.box[k]);
  return 0.5 * m;
}

}  // namespace

DensityResult compute_density(Particles& p, const CellList& cells, const Kernel& K, const Config& cfg,
                              const IdealGas& eos) {
  const int64_t n = p.size();
  const int dim = cfg.dim;
  const double Ns = cfg.n_smooth;
  // The minimum image is exact only for supports shorter than half the box.
  const double H_cap = std::min(cfg.ball_size_limit, half_min_box(cfg) * (1.0 - 1e-12));
  int64_t interactions = 0;
  int max_iter = 0;
  int64_t failed = -1;
  std::string failure;

#pragma omp parallel reduction(+ : interactions) reduction(max : max_iter) if (n > PARALLEL_MIN)
  {
    NeighbourScratch scratch;
    std::vector<Candidate> cand;
#pragma omp for schedule(dynamic, 64)
    for (int64_t i = 0; i < n; ++i) {
      if (!p.needs_density[i]) continue;
      double H = std::min(p.fball[i], H_cap);
      double R = 0.0;
      auto gather = [&](double radius) {
        R = radius;
        cand.clear();
        for_each_neighbour(cells, p.pos, i, R, scratch, [&](int64_t j, const double* d, double r2) {
          cand.push_back({j, std::sqrt(r2), {d[0], d[1], d[2]}});
        });
      };
      // Supports change little between steps: gather a little beyond, regather if H grows past it.
      gather(std::min(1.1 * H, H_cap));
      const double* vi = &p.vpred(i, 0);
      Sums fused;
      auto accumulate = [&](Sums& acc, const Candidate& c, double w, double dw, double q, double C, double iH) {
        const double m = p.mass[c.j];
        acc.rho += m * C * w;
        acc.drho -= m * C * iH * (dim * w + q * dw);
        ++acc.count;
        if (c.r > 0) {
          const double g = C * iH * dw / c.r;  // grad_i W = g * d
          const double* vj = &p.vpred(c.j, 0);
          const double dvx = vj[0] - vi[0], dvy = vj[1] - vi[1], dvz = vj[2] - vi[2];
          acc.dv += m * g * (dvx * c.d[0] + dvy * c.d[1] + dvz * c.d[2]);
          acc.cv[0] += m * g * (dvy * c.d[2] - dvz * c.d[1]);
          acc.cv[1] += m * g * (dvz * c.d[0] - dvx * c.d[2]);
          acc.cv[2] += m * g * (dvx * c.d[1] - dvy * c.d[0]);
        }
      };
      double lo = 0.0, hi = 0.0;  // bracket: f(lo) < 0 < f(hi) once set (0 = unset)
      bool too_large = false, converged = false;
      int it = 0;
      for (; it < 200; ++it) {
        // sum_j W and sum_j dW/dH with the H-dependent factors taken out of the loop,
        // and the density sums with the same kernel values: when this H converges
        // (after the first step, mostly at once) no second pass is needed.
        const double iH = 1.0 / H, C = K.norm * K.inv_pow(H);
        double sw = 0.0, sdq = 0.0;
        fused = {};
        for (const Candidate& c : cand) {
          if (c.r < H) {
            const double q = c.r * iH;
            double w, dw;
            kernel_w_dw(K.type, q, w, dw);
            sw += w;
            sdq += dim * w + q * dw;
            accumulate(fused, c, w, dw, q, C, iH);
          }
        }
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
        if (Hn > R) gather(std::min(1.25 * Hn, H_cap));
        H = Hn;
      }
      max_iter = std::max(max_iter, it);
      if (!converged && !too_large) {
#pragma omp critical
        {
          if (failed < 0) {
            failed = i;
            std::ostringstream os;
            os << "smoothing-length solve did not converge (fball " << H << ", " << cand.size() << " candidates"
               << (H < 1e-6 * R ? "; more particles coincide than nSmooth allows" : "") << ")";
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
      p.fball[i] = H;
      p.too_large[i] = too_large;
      // Density, grad-h term, velocity divergence and curl at the final H (fused
      // into the last Newton pass when it converged there).
      if (!converged) {
        const double iH = 1.0 / H, C = K.norm * K.inv_pow(H);
        fused = {};
        for (const Candidate& c : cand) {
          if (c.r >= H) continue;
          const double q = c.r * iH;
          double w, dw;
          kernel_w_dw(K.type, q, w, dw);
          accumulate(fused, c, w, dw, q, C, iH);
        }
      }
      const double rho = fused.rho, drho = fused.drho, dv = fused.dv;
      const double* cv = fused.cv;
      const int64_t count = fused.count;
      interactions += count;
      std::vector<uint32_t>& list = p.gather[i];
      list.clear();
      for (const Candidate& c : cand)
        if (c.r < H) list.push_back((uint32_t)c.j);
      double omega = too_large ? 1.0 : 1.0 + H / (dim * rho) * drho;
      p.rho[i] = rho;
      p.omega[i] = omega;
      p.divv[i] = dv / (rho * omega);
      p.curlv[i] = std::sqrt(cv[0] * cv[0] + cv[1] * cv[1] + cv[2] * cv[2]) / (rho * omega);
      update_thermo(p, eos, i);
    }
  }
  DensityResult res;
  res.interactions = interactions;
  res.max_iterations = max_iter;
  res.failed = failed;
  res.failure = failure;
  return res;
}

}  // namespace sph
