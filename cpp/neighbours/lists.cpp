#include "neighbours/lists.hpp"

#include "parallel.hpp"

namespace sph {

void NeighbourLists::resize(int64_t n) {
  arena.assign(1, {});
  unmarked.assign(1, {});
  list_start.assign(n, 0);
  list_size.assign(n, 0);
  list_owner.assign(n, 0);
  gather_valid = false;
  scatter.clear();
  scatter_start.assign(1, 0);
  scatter_slot.clear();
}

void NeighbourLists::start_lists(int threads) {
  if ((int)arena.size() < threads) arena.resize(threads);
  if ((int)unmarked.size() < threads) unmarked.resize(threads);
  for (auto& a : arena) a.clear();
  for (auto& u : unmarked) u.clear();
}

void NeighbourLists::permute(const Permutation& perm) {
  std::vector<uint32_t> new_index(perm.size());
  for (size_t k = 0; k < perm.size(); ++k) new_index[perm[k]] = (uint32_t)k;
  // The lists stay where they are in the arenas: their entries are renumbered,
  // and each particle's (start, size, owner) follows it.
  for (auto& a : arena) {
    const int64_t m = (int64_t)a.size();
#pragma omp parallel for schedule(static) if (m > PARALLEL_MIN)
    for (int64_t k = 0; k < m; ++k) a[k] = new_index[a[k]];
  }
  for (auto& u : unmarked)
    for (uint32_t& j : u) j = new_index[j];
  auto follow = [&](auto& v) {
    auto old = v;
    for (size_t k = 0; k < perm.size(); ++k) v[k] = old[perm[k]];
  };
  follow(list_start);
  follow(list_size);
  follow(list_owner);
  scatter.clear();
  scatter_start.assign(1, 0);
}

}  // namespace sph
