// Each of the engine's threads held on a core of its own for the length of a
// step, when the engine takes every core the process may use. Left to itself,
// the kernel kept both threads of a 2-thread engine on the one free core beside
// another process's busy core (a wake-up goes to the waker's core when no core
// is idle) and never moved them: 2 threads ran slower than 1. Held apart, one
// thread shares the busy core and the other has the free one, and the
// dynamically shared loops follow them (benchmarks/README.md, "Threads on a
// shared machine"). With fewer threads than cores the kernel can still find an
// idle core, so it places them; a user's own OpenMP binding is left alone.
#pragma once

#if defined(__linux__)
#include <sched.h>
#endif

namespace sph {

class CorePlacement {
 public:
  // Pins the threads of the next parallel regions (thread_limit() of them) if
  // wanted and the conditions above hold; the calling thread to the core it is
  // on, the others to the remaining cores in order.
  explicit CorePlacement(bool wanted);
  // Every thread back to the process's cores (threads the caller starts later,
  // and programs it runs, inherit the calling thread's).
  ~CorePlacement();
  CorePlacement(const CorePlacement&) = delete;
  CorePlacement& operator=(const CorePlacement&) = delete;
  bool pinned() const { return pinned_; }

 private:
  bool pinned_ = false;
  int threads_ = 0;
#if defined(__linux__)
  cpu_set_t cores_;  // the process's cores, given back at the end
#endif
};

}  // namespace sph
