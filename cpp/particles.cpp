#include "particles.hpp"

#include "config.hpp"

#include <utility>

namespace sph {

void Particles::resize(int64_t n) {
  pos.resize(n, 3); vel.resize(n, 3); acc.resize(n, 3); vpred.resize(n, 3);
  for (ScalarArray* a : {&mass, &ent, &entpred, &dent, &u, &rho, &fball, &omega, &pressure, &sound,
                         &divv, &curlv, &balsara, &dt_courant, &dt_accel})
    a->setZero(n);
  acc.setZero(); vpred.setZero();
  rung.setZero(n);
  iorder.resize(n);
  for (int64_t i = 0; i < n; ++i) iorder[i] = i;
  active.assign(n, 1); needs_density.assign(n, 1); too_large.assign(n, 0);
}

template <typename A>
static void permute_rows(A& a, const std::vector<int64_t>& perm) {
  // Copy back into the same buffer: numpy views of these arrays stay valid.
  A b(a.rows(), a.cols());
  const int64_t n = (int64_t)perm.size();
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
  for (int64_t i = 0; i < n; ++i) b.row(i) = a.row(perm[i]);
  a = b;
}

template <typename T>
static void permute_vec(std::vector<T>& a, const std::vector<int64_t>& perm) {
  std::vector<T> b(a.size());
  for (size_t i = 0; i < perm.size(); ++i) b[i] = a[perm[i]];
  a.swap(b);
}

void Particles::permute(const std::vector<int64_t>& perm) {
  for (Vec3Array* a : {&pos, &vel, &acc, &vpred}) permute_rows(*a, perm);
  for (ScalarArray* a : {&mass, &ent, &entpred, &dent, &u, &rho, &fball, &omega, &pressure, &sound,
                         &divv, &curlv, &balsara, &dt_courant, &dt_accel})
    permute_rows(*a, perm);
  permute_rows(rung, perm);
  permute_rows(iorder, perm);
  permute_vec(active, perm); permute_vec(needs_density, perm); permute_vec(too_large, perm);
}

void NeighbourLists::resize(int64_t n) {
  gather.assign(n, {});
  gather_valid = false;
  scatter.clear();
  scatter_start.assign(n + 1, 0);
}

void NeighbourLists::permute(const std::vector<int64_t>& perm) {
  std::vector<uint32_t> new_index(perm.size());
  for (size_t k = 0; k < perm.size(); ++k) new_index[perm[k]] = (uint32_t)k;
  // Moved, not copied: each list keeps its buffer.
  std::vector<std::vector<uint32_t>> moved(perm.size());
  for (size_t i = 0; i < perm.size(); ++i) moved[i] = std::move(gather[perm[i]]);
  gather.swap(moved);
  for (auto& list : gather)
    for (uint32_t& j : list) j = new_index[j];
  scatter.clear();
  scatter_start.assign(perm.size() + 1, 0);
}

}  // namespace sph
