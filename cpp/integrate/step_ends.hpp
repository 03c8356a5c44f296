// The ticks at which the particles' current steps end, and who ends at each, kept
// as steps close and wake-ups cut them short: a substep finds its tick and its
// active particles without reading every particle's end. A tick that many
// particles end at keeps only their count, and its particles are found by a scan.
#pragma once
#include <algorithm>
#include <cstdint>
#include <map>
#include <vector>

#include "parallel.hpp"

namespace sph {

class StepEnds {
 public:
  // Every particle's step ends at t_end[i] (a base step's start). One pass: each
  // thread counts its particles by end and lists them, until a list holds 1/16 of
  // all particles (its tick is then one of many, found by a scan).
  void start(const std::vector<int64_t>& t_end) {
    const int64_t n = (int64_t)t_end.size();
    n_ = n;
    ticks_.clear();
    struct Part { int64_t T, count; bool dropped; std::vector<uint32_t> who; };
    std::vector<std::vector<Part>> parts;  // per thread; few distinct ends (one per rung)
#pragma omp parallel if (n > PARALLEL_MIN)
    {
#pragma omp single
      parts.resize(thread_count());
      std::vector<Part>& mine = parts[thread_index()];
      size_t last = 0;  // consecutive particles mostly share an end
#pragma omp for schedule(static)
      for (int64_t i = 0; i < n; ++i) {
        const int64_t T = t_end[i];
        if (last >= mine.size() || mine[last].T != T) {
          last = 0;
          while (last < mine.size() && mine[last].T != T) ++last;
          if (last == mine.size()) mine.push_back({T, 0, false, {}});
        }
        Part& e = mine[last];
        ++e.count;
        if (e.dropped) continue;
        if (16 * (int64_t)e.who.size() >= n) {
          e.dropped = true;
          std::vector<uint32_t>().swap(e.who);
        } else {
          e.who.push_back((uint32_t)i);
        }
      }
    }
    for (const auto& part : parts)
      for (const Part& e : part) ticks_[e.T].count += e.count;
    for (auto& [T, t] : ticks_) {
      t.scan = 16 * t.count > n;  // (so is every tick a thread stopped listing)
      if (t.scan) continue;
      for (const auto& part : parts)  // in thread order: increasing
        for (const Part& e : part)
          if (e.T == T) t.who.insert(t.who.end(), e.who.begin(), e.who.end());
    }
  }
  // The earliest tick a step ends at.
  int64_t next() const { return ticks_.begin()->first; }
  // Particle i's step now ends at `to` (it ended at `from`, or at a taken tick if from < 0).
  void move(uint32_t i, int64_t from, int64_t to) {
    if (from >= 0) {
      auto it = ticks_.find(from);
      if (--it->second.count == 0) ticks_.erase(it);  // its stale entries go with it
    }
    Tick& t = ticks_[to];
    ++t.count;
    if (!t.scan) {
      t.who.push_back(i);
      shrink(t);
    }
  }
  // The listed particles' steps now end at t_end[i] (their old ends were taken).
  void add_all(const std::vector<uint32_t>& list, const std::vector<int64_t>& t_end) {
    Tick* t = nullptr;
    int64_t T = -1;
    for (uint32_t i : list) {
      if (t_end[i] != T) { T = t_end[i]; t = &ticks_[T]; }  // consecutive particles mostly share a rung
      ++t->count;
      if (!t->scan) {
        t->who.push_back(i);
        shrink(*t);
      }
    }
  }
  // The particles whose steps end at T (increasing), as t_end says; forgets T.
  // Returns false, listing none, for a tick of many: the caller scans for them.
  bool take(int64_t T, const std::vector<int64_t>& t_end, std::vector<uint32_t>& out) {
    auto it = ticks_.find(T);
    Tick t = std::move(it->second);
    ticks_.erase(it);
    out.clear();
    if (t.scan) return false;
    // Entries left behind by a move, and a particle that came back to T twice.
    for (uint32_t i : t.who)
      if (t_end[i] == T) out.push_back(i);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return true;
  }

 private:
  struct Tick {
    int64_t count = 0;
    bool scan = false;
    std::vector<uint32_t> who;  // a superset of the particles ending here, unless scan
  };
  // A tick of more than 1/16 of the particles is found by a scan, not a list.
  void shrink(Tick& t) const {
    if (t.scan || 16 * (int64_t)t.who.size() <= n_) return;
    t.scan = true;
    std::vector<uint32_t>().swap(t.who);
  }
  int64_t n_ = 0;
  std::map<int64_t, Tick> ticks_;
};

}  // namespace sph
