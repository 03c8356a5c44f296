#include "particles.hpp"

#include "config.hpp"

#include <algorithm>
#include <cstring>
#include <utility>

namespace sph {

void Particles::resize(int64_t n) {
  pos.resize(n, 3); vel.resize(n, 3); acc.resize(n, 3); vpred.resize(n, 3);
  for (ScalarArray* a : {&mass, &ent, &entpred, &dent, &u, &rho, &fball, &omega, &pressure, &sound,
                         &divv, &curlv, &balsara, &dt_courant, &dt_accel})
    a->setZero(n);
  rho_gm1.setOnes(n);
  acc.setZero(); vpred.setZero();
  rung.setZero(n);
  iorder.resize(n);
  for (int64_t i = 0; i < n; ++i) iorder[i] = i;
  active.assign(n, 1); needs_density.assign(n, 1); too_large.assign(n, 0);
  set_all_active();
  set_all_need_density();
}

static void all_indices(std::vector<uint32_t>& list, size_t n) {
  list.resize(n);
  for (size_t i = 0; i < n; ++i) list[i] = (uint32_t)i;
}

void Particles::set_all_active() {
  std::fill(active.begin(), active.end(), 1);
  all_indices(active_list, active.size());
}

void Particles::set_all_need_density() {
  std::fill(needs_density.begin(), needs_density.end(), 1);
  all_indices(density_list, needs_density.size());
}

void Particles::list_active() {
  active_list.clear();
  for (size_t i = 0; i < active.size(); ++i)
    if (active[i]) active_list.push_back((uint32_t)i);
}

template <typename A>
static void permute_rows(A& a, const std::vector<int64_t>& perm) {
  // Through a scratch buffer kept between calls (a fresh one per array and step
  // is fresh pages the kernel faults in and zeroes: ~200 MB a step at 128^3),
  // copied back into the same buffer: numpy views of these arrays stay valid.
  using T = typename A::Scalar;
  static thread_local std::vector<T> scratch;  // engines may step in parallel Python threads
  const int64_t n = (int64_t)perm.size(), w = a.cols();
  scratch.resize(n * w);
  T* d = a.data();
  T* b = scratch.data();
#pragma omp parallel if (n > PARALLEL_MIN)
  {
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i)
      for (int64_t k = 0; k < w; ++k) b[i * w + k] = d[perm[i] * w + k];  // row-major rows, or a column
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n * w; ++i) d[i] = b[i];
  }
}

template <typename T>
static void permute_vec(std::vector<T>& a, const std::vector<int64_t>& perm) {
  std::vector<T> b(a.size());
  for (size_t i = 0; i < perm.size(); ++i) b[i] = a[perm[i]];
  a.swap(b);
}

void Particles::permute(const std::vector<int64_t>& perm) {
  for (Vec3Array* a : {&pos, &vel, &acc, &vpred}) permute_rows(*a, perm);
  for (ScalarArray* a : {&mass, &ent, &entpred, &dent, &u, &rho, &rho_gm1, &fball, &omega, &pressure, &sound,
                         &divv, &curlv, &balsara, &dt_courant, &dt_accel})
    permute_rows(*a, perm);
  permute_rows(rung, perm);
  permute_rows(iorder, perm);
  permute_vec(active, perm); permute_vec(needs_density, perm); permute_vec(too_large, perm);
  // Flags moved with their particles; the index lists follow them.
  list_active();
  density_list.clear();
  for (size_t i = 0; i < needs_density.size(); ++i)
    if (needs_density[i]) density_list.push_back((uint32_t)i);
}

#if defined(__x86_64__) && defined(__GLIBCXX__)
static_assert(sizeof(Particles) == 472,
              "Particles gained or lost a member: list it in copy_from, permute and resize, then update this size");
#endif

void Particles::copy_from(const Particles& o) {
  if (o.size() != size()) { *this = o; return; }
  struct Block { char* dst; const char* src; size_t bytes; };
  std::vector<Block> blocks;
  auto add = [&](void* dst, const void* src, size_t bytes) {
    // 1 MB pieces, so the threads share every array.
    const size_t piece = size_t(1) << 20;
    for (size_t b = 0; b < bytes; b += piece)
      blocks.push_back({(char*)dst + b, (const char*)src + b, std::min(piece, bytes - b)});
  };
  for (auto [d, s] : {std::pair<Vec3Array*, const Vec3Array*>{&pos, &o.pos}, {&vel, &o.vel}, {&acc, &o.acc},
                      {&vpred, &o.vpred}})
    add(d->data(), s->data(), sizeof(double) * s->size());
  for (auto [d, s] : {std::pair<ScalarArray*, const ScalarArray*>{&mass, &o.mass}, {&ent, &o.ent},
                      {&entpred, &o.entpred}, {&dent, &o.dent}, {&u, &o.u}, {&rho, &o.rho}, {&rho_gm1, &o.rho_gm1},
                      {&fball, &o.fball}, {&omega, &o.omega}, {&pressure, &o.pressure}, {&sound, &o.sound},
                      {&divv, &o.divv}, {&curlv, &o.curlv}, {&balsara, &o.balsara}, {&dt_courant, &o.dt_courant},
                      {&dt_accel, &o.dt_accel}})
    add(d->data(), s->data(), sizeof(double) * s->size());
  add(rung.data(), o.rung.data(), sizeof(int32_t) * o.rung.size());
  add(iorder.data(), o.iorder.data(), sizeof(int64_t) * o.iorder.size());
  add(active.data(), o.active.data(), o.active.size());
  add(needs_density.data(), o.needs_density.data(), o.needs_density.size());
  add(too_large.data(), o.too_large.data(), o.too_large.size());
  const int64_t nb = (int64_t)blocks.size();
#pragma omp parallel for schedule(static) if (size() > PARALLEL_MIN)
  for (int64_t b = 0; b < nb; ++b) std::memcpy(blocks[b].dst, blocks[b].src, blocks[b].bytes);
  active_list = o.active_list;
  density_list = o.density_list;
}

void NeighbourLists::resize(int64_t n) {
  arena.assign(1, {});
  list_start.assign(n, 0);
  list_size.assign(n, 0);
  list_owner.assign(n, 0);
  gather_valid = false;
  scatter.clear();
  scatter_start.assign(1, 0);
  scatter_slot.assign(n, 0);
}

void NeighbourLists::start_lists(int threads) {
  if ((int)arena.size() < threads) arena.resize(threads);
  for (auto& a : arena) a.clear();
}

void NeighbourLists::permute(const std::vector<int64_t>& perm) {
  std::vector<uint32_t> new_index(perm.size());
  for (size_t k = 0; k < perm.size(); ++k) new_index[perm[k]] = (uint32_t)k;
  // The lists stay where they are in the arenas: their entries are renumbered,
  // and each particle's (start, size, owner) follows it.
  for (auto& a : arena) {
    const int64_t m = (int64_t)a.size();
#pragma omp parallel for schedule(static) if (m > PARALLEL_MIN)
    for (int64_t k = 0; k < m; ++k) a[k] = new_index[a[k]];
  }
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
