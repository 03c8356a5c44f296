#include "passes/forces.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "neighbours/walk.hpp"
#include "parallel.hpp"
#include "passes/pairs_avx512.hpp"
#include "passes/pairs_lanes.hpp"
#include "simd/compress.hpp"

namespace sph {

namespace {

// Particle i's results from its sums over every pair.
void store_force(Particles& p, const Config& cfg, const IdealGas& eos, int64_t i, double H, double ax, double ay,
                 double az, double du, double max_signal) {
  p.acc(i, 0) = ax; p.acc(i, 1) = ay; p.acc(i, 2) = az;
  p.dthermal[i] = eos.dthermal_from_du_f(du, p.rho_gm1[i]);
  set_criteria(p, cfg, i, H, max_signal);
}

// The vector loop for these settings (BOTH: the symmetric pass's), chosen once per force pass.
template <int KT, bool BOTH>
PairSumsFn pair_sums_for(const PairSettings& s) {
  return with_pair_flags(s.flags, [](auto f) -> PairSumsFn {
    constexpr int F = decltype(f)::value;
#ifdef SPH_AVX512
    if constexpr (!BOTH) return pair_sums_avx512<KT, F>;
#endif
    return pair_sums_lanes<KT, F, BOTH>;
  });
}

// The scalar reference (Config::simd off): one pair, the flags chosen at run time.
template <int KT>
PairTerms<double> scalar_pair(const ForceRecord& a, const ForceRecord& b, const double* d, double r,
                              const PairSettings& s) {
  return with_pair_flags(s.flags, [&](auto f) {
    return force_pair<KT, decltype(f)::value, false>(a, b, d[0], d[1], d[2], r, s);
  });
}

template <int KT>
ForceResult force_loop(Particles& p, const NeighbourLists& nb, const Config& cfg, const IdealGas& eos,
                       ForceScratch& scratch) {
  const int64_t nactive = (int64_t)p.active_list.size();
  const PairSettings s(cfg);
  const ForceRecord* rec = scratch.records.data();
  int8_t* max_nb_rung = scratch.max_nb_rung.data();
  int64_t interactions = 0, updates = 0;
  const bool simd = cfg.simd;
  const PairSumsFn pair_sums = pair_sums_for<KT, false>(s);
#pragma omp parallel reduction(+ : interactions, updates) if (nactive > PARALLEL_MIN)
  {
  std::vector<uint32_t> nbrs;
#pragma omp for schedule(dynamic, 64)
  for (int64_t slot = 0; slot < nactive; ++slot) {
    const uint32_t i = p.active_list[slot];
    const int64_t s0 = nb.scatter_start[slot], s1 = nb.scatter_start[slot + 1];
    const ForceRecord& a = rec[i];
    double ax = 0, ay = 0, az = 0, du = 0;
    double max_signal = s.signal.alone(a.c);
    int nb_rung = 0;
    int64_t count = 0;
    if (simd) {
      // Every j with r < max(H_i, H_j): i's gather list (itself included: r = 0
      // adds nothing) and the j that see i, padded with i to whole lanes.
      const NeighbourLists::Span own = nb.gather(i);
      nbrs.assign(own.begin(), own.end());
      nbrs.insert(nbrs.end(), nb.scatter.begin() + s0, nb.scatter.begin() + s1);
      while (nbrs.size() % 8) nbrs.push_back((uint32_t)i);
      LanePairSums lanes(max_signal);
      pair_sums(a, rec, nbrs.data(), (int64_t)nbrs.size(), p.rung.data(), cfg.box, s, lanes, OtherSide{});
      ax = LanePairSums::sum(lanes.ax);
      ay = LanePairSums::sum(lanes.ay);
      az = LanePairSums::sum(lanes.az);
      du = LanePairSums::sum(lanes.du);
      max_signal = LanePairSums::max(lanes.signal);
      nb_rung = LanePairSums::max(lanes.rung);
      count = lanes.count;
    }
    auto pair = [&](uint32_t j) {
      const ForceRecord& b = rec[j];
      double d[3];
      separation(a.x, b.x, cfg.box, cfg.dim, d);
      const double r = std::sqrt(norm2(d));
      if (r == 0.0) return;  // coincident particles exert no pair force
      const PairTerms<double> t = scalar_pair<KT>(a, b, d, r, s);
      ax += t.coef_i * d[0];
      ay += t.coef_i * d[1];
      az += t.coef_i * d[2];
      du += t.du_i;
      max_signal = std::max(max_signal, t.signal_i);
      nb_rung = std::max(nb_rung, (int)p.rung[j]);
      ++count;
    };
    if (!simd) {
      for (uint32_t j : nb.gather(i))
        if (j != i) pair(j);
      for (int64_t k = s0; k < s1; ++k) pair(nb.scatter[k]);
    }
    store_force(p, cfg, eos, i, a.H, ax, ay, az, du, max_signal);
    max_nb_rung[i] = (int8_t)nb_rung;
    interactions += count;
    ++updates;
  }
  }
  return {interactions, updates};
}

// The pairs of i's gather list that i handles in the symmetric pass, into out
// (room for 4 past the last): j with H_j < H_i, or H_j = H_i and j > i. A pair
// interacts when r < max(H_i, H_j), so it is in the list of the particle with the
// larger support (in both when they are equal): each pair is handled once, by
// list membership alone, with no distance compared again.
int64_t handled_pairs(const NeighbourLists::Span list, uint32_t i, const double* fball, uint32_t* out) {
  const double Hi = fball[i];
  const int64_t n = (int64_t)list.size();
  int64_t m = 0, c = 0;
#ifdef __AVX2__
  // Indices as signed 32-bit gather offsets and compares: the caller keeps them below 2^31.
  const __m256d vHi = _mm256_set1_pd(Hi);
  const __m128i vi = _mm_set1_epi32((int32_t)i);
  for (; c + 4 <= n; c += 4) {
    const __m128i idx = _mm_loadu_si128((const __m128i*)(list.b + c));
    const __m256d Hj = _mm256_i32gather_pd(fball, idx, 8);
    const int after = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(idx, vi)));
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(Hj, vHi, _CMP_LT_OQ)) |
                     (_mm256_movemask_pd(_mm256_cmp_pd(Hj, vHi, _CMP_EQ_OQ)) & after);
    Compress4(mask).store(out + m, idx);
    m += __builtin_popcount(mask);
  }
#endif
  for (; c < n; ++c) {
    const uint32_t j = list.b[c];
    out[m] = j;
    m += (fball[j] < Hi) | ((fball[j] == Hi) & (j > i));
  }
  return m;
}

// Every particle active: each pair once (handled_pairs), its terms added to both
// particles, block by block, each after its neighbours of earlier colours
// (neighbours/force_blocks.hpp). Half the pair evaluations of force_loop, and no
// scatter lists.
template <int KT>
ForceResult force_loop_symmetric(Particles& p, const NeighbourLists& nb, const CellList& cells, const Config& cfg,
                                 const IdealGas& eos, ForceScratch& scratch) {
  const int64_t n = p.size();
  const PairSettings s(cfg);
  const PairSumsFn pair_sums = pair_sums_for<KT, true>(s);
  const ForceBlocks& fb = scratch.blocks;
  const ForceRecord* rec = scratch.records.data();
  scratch.totals.resize(n);
  PairTotals* totals = scratch.totals.data();
  int64_t interactions = 0;
  BlockQueue queue(fb);
#pragma omp parallel reduction(+ : interactions) if (n > PARALLEL_MIN)
  {
    std::vector<uint32_t> nbrs;
    auto handle = [&](uint32_t i) {
      const ForceRecord& a = rec[i];
      const NeighbourLists::Span own = nb.gather(i);
      if (nbrs.size() < own.size() + 8) nbrs.resize(2 * (own.size() + 8));  // never shrunk: no refills
      int64_t m = handled_pairs(own, i, p.fball.data(), nbrs.data());
      while (m % 8) nbrs[m++] = i;  // r = 0 lanes: nothing on either side
      LanePairSums lanes(s.signal.alone(a.c));
      pair_sums(a, rec, nbrs.data(), m, p.rung.data(), cfg.box, s, lanes, OtherSide{totals, p.rung[i]});
      PairTotals& t = totals[i];
      t.a[0] += LanePairSums::sum(lanes.ax);
      t.a[1] += LanePairSums::sum(lanes.ay);
      t.a[2] += LanePairSums::sum(lanes.az);
      t.du += LanePairSums::sum(lanes.du);
      t.signal = std::max(t.signal, LanePairSums::max(lanes.signal));
      t.rung = std::max(t.rung, LanePairSums::max(lanes.rung));
      interactions += 2 * lanes.count;  // as many as the two particles' own loops
    };
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i) {
      PairTotals& t = totals[i];
      t.a[0] = t.a[1] = t.a[2] = t.du = 0.0;
      t.signal = s.signal.alone(rec[i].c);
      t.rung = 0;
    }
    for (int64_t b; (b = queue.next()) >= 0; queue.done(b))
      for (int64_t t = fb.block_start[b]; t < fb.block_start[b + 1]; ++t) {
        const int64_t c = fb.cells[t];
        for (int64_t q = cells.start[c]; q < cells.start[c + 1]; ++q) {
          const uint32_t i = (uint32_t)cells.index[q];
          if (p.fball[i] <= fb.H_split) handle(i);  // (the rest are the tail's)
        }
      }
#pragma omp barrier
#pragma omp single
    for (uint32_t i : scratch.tail) handle(i);
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i) {
      const PairTotals& t = totals[i];
      store_force(p, cfg, eos, i, rec[i].H, t.a[0], t.a[1], t.a[2], t.du, t.signal);
      scratch.max_nb_rung[i] = (int8_t)t.rung;
    }
  }
  return {interactions, n, (int64_t)scratch.tail.size(), fb.colours};
}
// Whether this pass can take the symmetric loop: every particle active, the
// vector loops on, and blocks for the grid with few supports too large for them.
// Decided by the particles alone, never by the thread count.
bool plan_symmetric(const Particles& p, const CellList& cells, const Config& cfg, ForceScratch& scratch) {
  const int64_t n = p.size();
  if (!cfg.symmetric_forces || !cfg.simd || n >= (int64_t(1) << 31) || (int64_t)p.active_list.size() != n ||
      (int64_t)p.density_list.size() != n)
    return false;
  const double* fball = p.fball.data();
  double H_max = 0.0;
#pragma omp parallel for reduction(max : H_max) schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) H_max = std::max(H_max, fball[i]);
  ForceBlocks& fb = scratch.blocks;
  fb.plan(cells, H_max);
  if (!fb.usable) return false;
  // (A NaN support too, so that no particle is skipped.)
  indices_where(n, scratch.tail, [&](int64_t i) { return !(fball[i] <= fb.H_split); });
  return (int64_t)scratch.tail.size() * 16 <= n;  // they run on one thread
}

}  // namespace

ForceResult compute_forces(Particles& p, NeighbourLists& nb, const CellList& cells, const Kernel& K, const Config& cfg,
                           const IdealGas& eos, ForceScratch& scratch) {
  const int64_t n = p.size();
  const bool symmetric = plan_symmetric(p, cells, cfg, scratch);
  if (!symmetric) build_scatter(p, nb, cfg, scratch.scatter);
  scratch.records.resize(n);
  scratch.max_nb_rung.resize(n);  // set for the active particles
  ForceRecord* rec = scratch.records.data();
  const int64_t nlist = (int64_t)p.density_list.size();
#pragma omp parallel for schedule(static) if (nlist > PARALLEL_MIN)
  for (int64_t q = 0; q < nlist; ++q) rec[p.density_list[q]] = force_record(p, K, eos, p.density_list[q]);
  // And of the few particles a grown support took in beyond the marked ones: else
  // their records are whatever an earlier pass left (old positions, or none at all
  // in an engine restored from a checkpoint).
  for (const auto& u : nb.unmarked)
    for (uint32_t j : u) rec[j] = force_record(p, K, eos, j);
  return with_kernel_type(K.type, [&](auto kt) {
    constexpr int KT = decltype(kt)::value;
    return symmetric ? force_loop_symmetric<KT>(p, nb, cells, cfg, eos, scratch) : force_loop<KT>(p, nb, cfg, eos, scratch);
  });
}

}  // namespace sph
