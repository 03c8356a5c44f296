// The engine's parallel building blocks on OpenMP (serial without it): thread
// counts, per-thread vectors, and the ordered parallel scans and counting sorts
// that give the same result on any number of threads.
#pragma once
#include <cstdint>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace sph {

// Below this many particles a loop runs on one thread: forking costs more than it saves.
constexpr long PARALLEL_MIN = 2048;

// Threads of the enclosing parallel region and this thread's number (1 and 0 without OpenMP).
inline int thread_count() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}
inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
// The threads the next parallel regions have: n, or as OpenMP decides if n <= 0.
inline void use_threads(int n) {
#ifdef _OPENMP
  if (n > 0) omp_set_num_threads(n);
#else
  (void)n;
#endif
}
// The threads the next parallel region will have.
inline int thread_limit() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// A vector alone on its cache line, for the per-thread vectors that threads
// append to side by side: packed, their headers share a line, and every append
// by one thread evicts the other's copy (false sharing; the density pass's list
// arenas paid this on every particle).
template <typename T>
struct alignas(64) ThreadVector : std::vector<T> {};

// out = the i < n with keep(i), increasing, found in parallel: each thread lists
// its static range and the ranges are joined in thread order (the same list on
// any number of threads). keep(i) may write i's own entries.
template <typename Keep>
void indices_where(int64_t n, std::vector<uint32_t>& out, Keep keep) {
  out.clear();
  std::vector<ThreadVector<uint32_t>> parts;
#pragma omp parallel if (n > PARALLEL_MIN)
  {
#pragma omp single
    parts.resize(thread_count());
    std::vector<uint32_t>& mine = parts[thread_index()];
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i)
      if (keep(i)) mine.push_back((uint32_t)i);
  }
  for (const auto& part : parts) out.insert(out.end(), part.begin(), part.end());
}

// counts[b] = how many i < n have bin(i) == b (0 <= bin(i) < nbins), counted in
// parallel: each thread its own counts, added up at the end.
template <typename Bin>
std::vector<int64_t> histogram(int64_t n, int nbins, Bin bin) {
  std::vector<int64_t> counts(nbins, 0);
#pragma omp parallel if (n > PARALLEL_MIN)
  {
    std::vector<int64_t> mine(nbins, 0);
#pragma omp for schedule(static) nowait
    for (int64_t i = 0; i < n; ++i) ++mine[bin(i)];
#pragma omp critical
    for (int b = 0; b < nbins; ++b) counts[b] += mine[b];
  }
  return counts;
}

// The layout of a stable counting sort whose items are split among the threads
// of a parallel region in order: bins one after another and, within a bin, the
// threads' runs in thread order, so each bin keeps its items in their order
// whatever the number of threads.
// Called by every thread of the enclosing parallel region once each has set
// count[t][b], its items in bin b (count and part sized for the team; part has
// threads + 1 zeros). On return count[t][b] is the slot of thread t's first item
// of bin b, bin_start[b] that of the bin's first (bin_start[nbins] the total).
// Each thread lays out a range of bins; barriers before and after.
inline void bin_offsets(std::vector<std::vector<int64_t>>& count, std::vector<int64_t>& part, int64_t nbins,
                        int64_t* bin_start) {
  const int nt = thread_count(), t = thread_index();
#pragma omp barrier
  const int64_t b0 = nbins * t / nt, b1 = nbins * (t + 1) / nt;
  int64_t sum = 0;
  for (int64_t b = b0; b < b1; ++b)
    for (int u = 0; u < nt; ++u) sum += count[u][b];
  part[t + 1] = sum;
#pragma omp barrier
  int64_t at = 0;
  for (int u = 0; u <= t; ++u) at += part[u];
  for (int64_t b = b0; b < b1; ++b) {
    bin_start[b] = at;
    for (int u = 0; u < nt; ++u) {
      const int64_t c = count[u][b];
      count[u][b] = at;
      at += c;
    }
  }
  if (t == nt - 1) bin_start[nbins] = at;
#pragma omp barrier
}

}  // namespace sph
