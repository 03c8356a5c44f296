// The layout of a stable counting sort whose items are split among the threads
// of a parallel region in order: bins one after another and, within a bin, the
// threads' runs in thread order, so each bin keeps its items in their order
// whatever the number of threads.
#pragma once
#include <cstdint>
#include <vector>

#include "config.hpp"

namespace sph {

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
