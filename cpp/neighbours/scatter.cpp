#include "neighbours/scatter.hpp"

#include <algorithm>
#ifdef __AVX2__
#include <immintrin.h>
#endif

#include "neighbours/cells.hpp"
#include "parallel.hpp"
#include "simd/compress.hpp"

namespace sph {

namespace {

// The pairs (i, j) of j's gather list in which only j sees i: H_i < H_j, i active
// and r_ij >= H_i (gather lists hold r^2 < H^2, the test below), appended to out
// in list order; out needs room for 4 past the last pair. Returns their number.
int64_t scan_list(const Particles& p, uint32_t j, const NeighbourLists::Span list, const double* box, int dim,
                  std::pair<uint32_t, uint32_t>* out) {
  const double Hj = p.fball[j];
  const double* xj = &p.pos(j, 0);
  const double* fball = p.fball.data();
  const uint8_t* active = p.active.data();
  const int64_t n = (int64_t)list.size();
  int64_t m = 0, c = 0;
#ifdef __AVX2__
  // Four entries at a time, the same operations as separation() and norm2() in the
  // same order (no fused multiply-adds), so the same pairs. Gather indices are
  // signed 32-bit: 3 i must stay below 2^31.
  if (3 * p.size() < (int64_t(1) << 31)) {
    const double* pos = p.pos.data();
    const __m256d vHj = _mm256_set1_pd(Hj);
    const __m256i jhigh = _mm256_set1_epi64x((int64_t)j << 32);
    __m256d vx[3], half[3], L[3], mhalf[3];
    for (int k = 0; k < 3; ++k) {
      vx[k] = _mm256_set1_pd(xj[k]);
      L[k] = _mm256_set1_pd(box[k]);
      half[k] = _mm256_set1_pd(0.5 * box[k]);
      mhalf[k] = _mm256_set1_pd(-0.5 * box[k]);
    }
    for (; c + 4 <= n; c += 4) {
      const uint32_t* e = list.b + c;
      const __m128i idx = _mm_loadu_si128((const __m128i*)e);
      const __m256d Hi = _mm256_i32gather_pd(fball, idx, 8);
      const __m128i idx3 = _mm_add_epi32(idx, _mm_add_epi32(idx, idx));
      __m256d r2 = _mm256_setzero_pd();
      for (int k = 0; k < 3; ++k) {
        __m256d d = _mm256_setzero_pd();
        if (k < dim) {
          d = _mm256_sub_pd(_mm256_i32gather_pd(pos + k, idx3, 8), vx[k]);
          const __m256d up = _mm256_sub_pd(d, L[k]), down = _mm256_add_pd(d, L[k]);
          d = _mm256_blendv_pd(_mm256_blendv_pd(d, down, _mm256_cmp_pd(d, mhalf[k], _CMP_LT_OQ)), up,
                               _mm256_cmp_pd(d, half[k], _CMP_GT_OQ));
        }
        r2 = _mm256_add_pd(r2, _mm256_mul_pd(d, d));
      }
      const __m256d sees = _mm256_and_pd(_mm256_cmp_pd(vHj, Hi, _CMP_GT_OQ),
                                         _mm256_cmp_pd(r2, _mm256_mul_pd(Hi, Hi), _CMP_GE_OQ));
      const int act = (active[e[0]] != 0) | (active[e[1]] != 0) << 1 | (active[e[2]] != 0) << 2 |
                      (active[e[3]] != 0) << 3;
      const int mask = _mm256_movemask_pd(sees) & act;
      if (!mask) continue;
      const __m256i pairs = _mm256_or_si256(_mm256_cvtepu32_epi64(idx), jhigh);  // {i, j} as one 64-bit lane
      Compress4(mask).store((double*)(out + m), _mm256_castsi256_pd(pairs));
      m += __builtin_popcount(mask);
    }
  }
#endif
  for (; c < n; ++c) {
    const uint32_t i = list.b[c];
    const double Hi = fball[i];
    double d[3];
    separation(&p.pos(i, 0), xj, box, dim, d);
    // Every entry tested, the hits appended without a branch: whether H_j > H_i
    // is a coin toss on a uniform lattice.
    const bool j_sees_only = (Hj > Hi) & (active[i] != 0) & (norm2(d) >= Hi * Hi);
    out[m] = {i, j};
    m += j_sees_only;
  }
  return m;
}

}  // namespace

void build_scatter(const Particles& p, NeighbourLists& nb, const Config& cfg, ScatterScratch& scratch) {
  const int64_t nlist = (int64_t)p.density_list.size(), nactive = (int64_t)p.active_list.size();
  auto& found = scratch.found;
  auto& offset = scratch.offset;
  nb.scatter_start.resize(nactive + 1);
  nb.scatter_slot.resize(p.size());  // (here, not with the lists: a run whose passes are all symmetric never needs it)
  // Each thread scans a fixed, increasing range of j, so its pairs are sorted by j;
  // a stable counting sort by the slot of i (bin_offsets) then gives lists sorted
  // by (i, j) whatever the number of threads. Every stage runs in parallel.
#pragma omp parallel if (nlist > PARALLEL_MIN)
  {
    const int nt = thread_count(), t = thread_index();
#pragma omp single
    {
      found.resize(std::max<size_t>(found.size(), nt));
      offset.resize(std::max<size_t>(offset.size(), nt));
      scratch.part.assign(nt + 1, 0);
    }
#pragma omp for schedule(static)
    for (int64_t k = 0; k < nactive; ++k) nb.scatter_slot[p.active_list[k]] = (uint32_t)k;
    std::vector<std::pair<uint32_t, uint32_t>>& mine = found[t];
    const int64_t lo = nlist * t / nt, hi = nlist * (t + 1) / nt;
    size_t m = 0;
    for (int64_t q = lo; q < hi; ++q) {
      const uint32_t j = p.density_list[q];  // the particles whose lists are current
      const NeighbourLists::Span list = nb.gather(j);
      if (mine.size() < m + list.size() + 4) mine.resize(2 * (m + list.size() + 4));
      m += scan_list(p, j, list, cfg.box, cfg.dim, mine.data() + m);
    }
    mine.resize(m);
    // This thread's pairs by the slot of i, and their number per slot.
    std::vector<int64_t>& count = offset[t];
    count.assign(nactive, 0);
    for (auto& e : mine) {
      e.first = nb.scatter_slot[e.first];
      ++count[e.first];
    }
    bin_offsets(offset, scratch.part, nactive, nb.scatter_start.data());
#pragma omp single
    nb.scatter.resize(nb.scatter_start[nactive]);
    for (const auto& e : mine) nb.scatter[count[e.first]++] = e.second;
  }
}

}  // namespace sph
