#include "thread_placement.hpp"

#include <cstdlib>
#include <vector>

#include "parallel.hpp"

namespace sph {

#if defined(__linux__)

namespace {
// The OpenMP settings by which a user binds threads themselves.
bool user_binds_threads() {
  for (const char* var : {"OMP_PROC_BIND", "OMP_PLACES", "GOMP_CPU_AFFINITY"}) {
    const char* v = std::getenv(var);
    if (v && *v) return true;
  }
  return false;
}
}  // namespace

CorePlacement::CorePlacement(bool wanted) {
  threads_ = thread_limit();
  if (!wanted || threads_ < 2 || user_binds_threads()) return;
  if (sched_getaffinity(0, sizeof(cores_), &cores_) != 0 || CPU_COUNT(&cores_) != threads_) return;
  std::vector<int> core_of;  // thread t's core
  const int here = sched_getcpu();
  if (here >= 0 && here < CPU_SETSIZE && CPU_ISSET(here, &cores_)) core_of.push_back(here);
  for (int c = 0; c < CPU_SETSIZE && (int)core_of.size() < threads_; ++c)
    if (CPU_ISSET(c, &cores_) && c != here) core_of.push_back(c);
  pinned_ = true;
#pragma omp parallel num_threads(threads_)
  {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(core_of[thread_index()], &one);
    sched_setaffinity(0, sizeof(one), &one);  // (refused: the thread stays where it may run)
  }
}

CorePlacement::~CorePlacement() {
  if (!pinned_) return;
#pragma omp parallel num_threads(threads_)
  sched_setaffinity(0, sizeof(cores_), &cores_);
}

#else

CorePlacement::CorePlacement(bool) {}
CorePlacement::~CorePlacement() {}

#endif

}  // namespace sph
