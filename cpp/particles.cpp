#include "particles.hpp"

#include "parallel.hpp"

#include <algorithm>
#include <cstring>
#include <tuple>
#include <type_traits>
#include <utility>

namespace sph {

void Particles::resize(int64_t n) {
  pos.resize(n, 3); vel.resize(n, 3); acc.resize(n, 3); vpred.resize(n, 3);
  for (ScalarArray* a : {&mass, &thermal, &thermal_pred, &dthermal, &u, &rho, &fball, &omega, &divv, &curlv,
                         &dt_courant, &dt_accel})
    a->setZero(n);
  rho_gm1.setOnes(n);
  acc.setZero(); vpred.setZero();
  rung.setZero(n);
  iorder.resize(n);
  for (int64_t i = 0; i < n; ++i) iorder[i] = i;
  active.assign(n, 1); needs_density.assign(n, 1);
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
  indices_where((int64_t)active.size(), active_list, [&](int64_t i) { return active[i] != 0; });
}

// Every per-particle array, once: permute walks this list (resize sets
// each array's own starting values). A member missing here would silently not move.
constexpr auto PARTICLE_ARRAYS = std::make_tuple(
    &Particles::pos, &Particles::vel, &Particles::acc, &Particles::vpred, &Particles::mass, &Particles::thermal,
    &Particles::thermal_pred, &Particles::dthermal, &Particles::u, &Particles::rho, &Particles::fball, &Particles::omega,
    &Particles::divv, &Particles::curlv, &Particles::rho_gm1, &Particles::dt_courant, &Particles::dt_accel,
    &Particles::rung, &Particles::iorder, &Particles::active, &Particles::needs_density);

#if defined(__x86_64__) && defined(__GLIBCXX__)
static_assert(sizeof(Particles) == 400,
              "Particles gained or lost a member: list it in PARTICLE_ARRAYS and resize, then update this size");
#endif

template <typename F>
static void for_each_array(Particles& p, F&& f) {
  std::apply([&](auto... m) { (f(p.*m), ...); }, PARTICLE_ARRAYS);
}
template <typename A>
static size_t entries(const A& a) { return (size_t)a.size(); }  // Eigen arrays and vectors alike

// new[i] = old[perm[i]] for one array (rows of width w = size / n), through the
// scratch buffer b, copied back into the same buffer: numpy views of these arrays
// stay valid. The scratch is lent, not allocated: a fresh buffer per array and
// step is fresh pages the kernel faults in and zeroes (~200 MB a step at 128^3),
// and one kept for the permutes alone was 24 bytes a particle more.
template <typename A>
static void permute_array(A& a, const Permutation& perm, void* scratch) {
  using T = std::remove_reference_t<decltype(*a.data())>;
  const int64_t n = (int64_t)perm.size(), w = n ? (int64_t)entries(a) / n : 1;
  T* d = a.data();
  T* b = static_cast<T*>(scratch);
#pragma omp parallel if (n > PARALLEL_MIN)
  {
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i)
      for (int64_t k = 0; k < w; ++k) b[i * w + k] = d[perm[i] * w + k];
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n * w; ++i) d[i] = b[i];
  }
}

void Particles::permute(const Permutation& perm, void* scratch, size_t scratch_bytes) {
  std::vector<double> own;  // (a constructor's first sort: no force records yet)
  if (scratch_bytes < perm.size() * PERMUTE_SCRATCH_BYTES) {
    own.resize(perm.size() * PERMUTE_SCRATCH_BYTES / sizeof(double));
    scratch = own.data();
  }
  for_each_array(*this, [&](auto& a) { permute_array(a, perm, scratch); });
  list_flags();  // the flags moved with their particles; the index lists follow them
}

void Particles::list_flags() {
  list_active();
  indices_where((int64_t)needs_density.size(), density_list, [&](int64_t i) { return needs_density[i] != 0; });
}

// The arrays SavedState keeps, each beside its particle array.
constexpr auto SAVED_ARRAYS = std::make_tuple(
    std::make_pair(&SavedState::pos, &Particles::pos), std::make_pair(&SavedState::vel, &Particles::vel),
    std::make_pair(&SavedState::acc, &Particles::acc),
    std::make_pair(&SavedState::thermal, &Particles::thermal), std::make_pair(&SavedState::dthermal, &Particles::dthermal),
    std::make_pair(&SavedState::rho, &Particles::rho), std::make_pair(&SavedState::fball, &Particles::fball),
    std::make_pair(&SavedState::omega, &Particles::omega), std::make_pair(&SavedState::divv, &Particles::divv),
    std::make_pair(&SavedState::curlv, &Particles::curlv),
    std::make_pair(&SavedState::dt_courant, &Particles::dt_courant),
    std::make_pair(&SavedState::dt_accel, &Particles::dt_accel), std::make_pair(&SavedState::rung, &Particles::rung),
    std::make_pair(&SavedState::active, &Particles::active),
    std::make_pair(&SavedState::needs_density, &Particles::needs_density));

#if defined(__x86_64__) && defined(__GLIBCXX__)
static_assert(sizeof(SavedState) == 256,
              "SavedState gained or lost a member: list it in SAVED_ARRAYS, then update this size");
#endif

namespace {

struct Span { char* dst; const char* src; size_t bytes; };

// Every span copied by all threads, each an equal share of their bytes laid end to
// end: whole arrays in turn left one thread with 2.4x the other's bytes on the 3D
// tube (pos, vel, acc are 3-vectors).
void copy_spans(const std::vector<Span>& spans, int64_t n) {
  size_t total = 0;
  for (const Span& a : spans) total += a.bytes;
#pragma omp parallel if (n > PARALLEL_MIN)
  {
    const size_t lo = total * thread_index() / thread_count(), hi = total * (thread_index() + 1) / thread_count();
    size_t at = 0;  // where the current span starts in the concatenation
    for (const Span& a : spans) {
      const size_t b = std::max(lo, at), e = std::min(hi, at + a.bytes);
      if (b < e) std::memcpy(a.dst + (b - at), a.src + (b - at), e - b);
      at += a.bytes;
    }
  }
}

// One array's copy: a first save allocates (dst = src); later ones, and every
// restore, find the sizes equal and copy into the buffer already there.
template <typename A>
void add_span(A& dst, const A& src, std::vector<Span>& spans) {
  if (entries(dst) != entries(src)) dst = src;
  spans.push_back({(char*)dst.data(), (const char*)src.data(), sizeof(*src.data()) * entries(src)});
}

}  // namespace

void SavedState::save(const Particles& p) {
  std::vector<Span> spans;
  std::apply([&](auto... m) { (add_span(this->*(m.first), p.*(m.second), spans), ...); }, SAVED_ARRAYS);
  copy_spans(spans, p.size());
}

void SavedState::restore(Particles& p) const {
  std::vector<Span> spans;
  std::apply([&](auto... m) { (add_span(p.*(m.second), this->*(m.first), spans), ...); }, SAVED_ARRAYS);
  copy_spans(spans, p.size());
  p.list_flags();
}

}  // namespace sph
