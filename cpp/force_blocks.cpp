#include "force_blocks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sph {

namespace {
// Blocks of one colour for the threads to share: fewer, and one slow block holds
// every thread at the colour's end.
constexpr int64_t MIN_BLOCKS_PER_COLOUR = 4;
// Distances compared with a margin for the rounding of cell widths.
constexpr double MARGIN = 1.0 + 1e-9;
}  // namespace

void ForceBlocks::plan(const CellList& cl, double H_max) {
  usable = false;
  cells.clear();
  block_start.assign(1, 0);
  colour_start.assign(1, 0);
  int nb[3] = {1, 1, 1};
  H_split = std::numeric_limits<double>::infinity();
  int coloured = 0;
  for (int k = 0; k < cl.dim; ++k) {
    const int n = cl.ncell[k];
    const double w = cl.width[k];
    // Cells a block needs for every support, between 2 and 4: wider blocks leave
    // too few of them, and the rare larger supports go to the serial tail.
    const double need = std::ceil(2.0 * (H_max + cl.skin) * MARGIN / w);
    const int b = (int)std::min(std::max(need, 2.0), 4.0);
    int m = n / b;
    m -= m % 2;  // an even count, so the parity alternates across the periodic wrap
    if (m < 2) continue;  // the whole axis one block: nothing to keep apart along it
    nb[k] = m;
    ++coloured;
    // Every block spans at least n / m cells; a pair inside H_split of a block's
    // particle (each up to skin outside its cell) stays within half that gap.
    H_split = std::min(H_split, (n / m) * w / (2.0 * MARGIN) - cl.skin);
  }
  const int64_t nblocks = (int64_t)nb[0] * nb[1] * nb[2];
  if (coloured == 0 || !(H_split > 0) || nblocks >> coloured < MIN_BLOCKS_PER_COLOUR) return;
  // Each cell's block, and the blocks ordered by colour, then by block index.
  const int64_t nc = cl.ncells();
  std::vector<int64_t> block_of(nc);
  for (int64_t c = 0; c < nc; ++c) {
    int cc[3];
    cl.cell_coords(c, cc);
    int64_t b = 0;
    for (int k = 2; k >= 0; --k) b = b * nb[k] + (int64_t)cc[k] * nb[k] / cl.ncell[k];
    block_of[c] = b;
  }
  auto colour_of = [&](int64_t b) {
    const int64_t bx = b % nb[0], by = (b / nb[0]) % nb[1], bz = b / ((int64_t)nb[0] * nb[1]);
    return (int)((bx & 1) | (by & 1) << 1 | (bz & 1) << 2);
  };
  std::vector<int64_t> rank(nblocks), blocks_by_colour;
  for (int colour = 0; colour < 8; ++colour) {
    const int64_t before = (int64_t)blocks_by_colour.size();
    for (int64_t b = 0; b < nblocks; ++b)
      if (colour_of(b) == colour) { rank[b] = (int64_t)blocks_by_colour.size(); blocks_by_colour.push_back(b); }
    if ((int64_t)blocks_by_colour.size() > before) colour_start.push_back((int64_t)blocks_by_colour.size());
  }
  // Cells bucketed by the rank of their block, each bucket in Morton order.
  std::vector<int64_t> count(nblocks + 1, 0);
  for (int64_t c = 0; c < nc; ++c) ++count[rank[block_of[c]] + 1];
  for (int64_t r = 0; r < nblocks; ++r) count[r + 1] += count[r];
  block_start = count;
  cells.resize(nc);
  for (int64_t c : cl.morton) cells[count[rank[block_of[c]]]++] = c;
  // Neighbours by rank; on an axis of one or two blocks some offsets name the same block.
  std::vector<std::vector<int64_t>> later_of(nblocks);
  earlier_count.assign(nblocks, 0);
  for (int64_t b = 0; b < nblocks; ++b) {
    const int bc[3] = {(int)(b % nb[0]), (int)((b / nb[0]) % nb[1]), (int)(b / ((int64_t)nb[0] * nb[1]))};
    std::vector<int64_t> around;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int d[3] = {dx, dy, dz};
          int64_t o = 0;
          for (int k = 2; k >= 0; --k) o = o * nb[k] + (bc[k] + d[k] + nb[k]) % nb[k];
          if (colour_of(o) > colour_of(b)) around.push_back(o);
        }
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    for (int64_t o : around) {
      later_of[rank[b]].push_back(rank[o]);
      ++earlier_count[rank[o]];
    }
  }
  later_start.assign(1, 0);
  later.clear();
  for (const auto& l : later_of) {
    later.insert(later.end(), l.begin(), l.end());
    later_start.push_back((int64_t)later.size());
  }
  usable = true;
}

BlockQueue::BlockQueue(const ForceBlocks& fb)
    : fb_(fb), nblocks_(fb.blocks()), waiting_(new std::atomic<int32_t>[fb.blocks()]),
      ready_(new std::atomic<int64_t>[fb.blocks()]) {
  for (int64_t b = 0; b < nblocks_; ++b) {
    waiting_[b].store(fb.earlier_count[b], std::memory_order_relaxed);
    ready_[b].store(-1, std::memory_order_relaxed);
  }
  for (int64_t b = 0; b < nblocks_; ++b)
    if (fb.earlier_count[b] == 0) push(b);
}

void BlockQueue::push(int64_t b) {
  ready_[pushed_.fetch_add(1, std::memory_order_relaxed)].store(b, std::memory_order_release);
}

int64_t BlockQueue::next() {
  const int64_t k = taken_.fetch_add(1, std::memory_order_relaxed);
  if (k >= nblocks_) return -1;
  // Slot k fills: every block not yet pushed waits on one that is running.
  int64_t b;
  while ((b = ready_[k].load(std::memory_order_acquire)) < 0) {
#if defined(__x86_64__)
    __builtin_ia32_pause();
#endif
  }
  return b;
}

void BlockQueue::done(int64_t b) {
  // acq_rel: the last neighbour done makes every earlier one's sums visible to the next block's thread.
  for (int64_t t = fb_.later_start[b]; t < fb_.later_start[b + 1]; ++t)
    if (waiting_[fb_.later[t]].fetch_sub(1, std::memory_order_acq_rel) == 1) push(fb_.later[t]);
}

}  // namespace sph
