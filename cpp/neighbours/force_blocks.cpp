#include "neighbours/force_blocks.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <thread>

namespace sph {

namespace {
// Blocks of one colour for the threads to share: fewer, and the pass is nearly serial.
constexpr int64_t MIN_BLOCKS_PER_COLOUR = 4;
// Fewer blocks than this with two colours an axis, and three are tried: the last
// block to finish holds the other threads, and a thin tube had 10 blocks.
constexpr int64_t FEW_BLOCKS = 32;
// Distances compared with a margin for the rounding of cell widths.
constexpr double MARGIN = 1.0 + 1e-9;

// Blocks along one axis of n cells of width w, for supports up to H_max, with k
// colours repeating along it. Blocks of one colour are k - 1 blocks apart, so a
// block may reach (k - 1) / 2 of a block beyond its own cells.
struct AxisPlan {
  int blocks = 1, colours = 1;  // one block, one colour: nothing kept apart along the axis
  double H_split = std::numeric_limits<double>::infinity();
};

AxisPlan axis_plan(int n, double w, double H_max, double skin, int k) {
  // Cells a block needs for every support, up to twice the least: wider blocks leave
  // too few of them, and the rare larger supports go to the serial tail.
  const double least = k == 2 ? 2.0 : 1.0;
  const double need = std::ceil(2.0 * (H_max + skin) * MARGIN / ((k - 1) * w));
  const int b = (int)std::min(std::max(need, least), 2.0 * least);
  int m = n / b;
  m -= m % k;  // whole periods of the colours, so they repeat across the periodic wrap
  if (m < k) return {};
  // Every block spans at least n / m cells; a pair inside H_split of a block's
  // particle (each up to skin outside its cell) stays within (k - 1) / 2 of that.
  return {m, k, (n / m) * w * (k - 1) / (2.0 * MARGIN) - skin};
}

// The blocks along each axis and the colours repeating along it; blocks are
// numbered x fastest.
struct BlockGrid {
  int blocks[3], colours[3];
  int64_t count() const { return (int64_t)blocks[0] * blocks[1] * blocks[2]; }
  void coords_of(int64_t b, int bc[3]) const {
    bc[0] = (int)(b % blocks[0]);
    bc[1] = (int)((b / blocks[0]) % blocks[1]);
    bc[2] = (int)(b / ((int64_t)blocks[0] * blocks[1]));
  }
};

std::vector<int> block_colours(const BlockGrid& g) {
  const int* ncol = g.colours;
  std::vector<int> colour(g.count());
  for (int64_t b = 0; b < g.count(); ++b) {
    int bc[3];
    g.coords_of(b, bc);
    colour[b] = bc[0] % ncol[0] + ncol[0] * (bc[1] % ncol[1] + ncol[1] * (bc[2] % ncol[2]));
  }
  return colour;
}

// Each block's rank: the blocks ranked by colour, then by block index.
std::vector<int64_t> ranks_by_colour(const std::vector<int>& colour, int ncolours) {
  const int64_t nblocks = (int64_t)colour.size();
  std::vector<int64_t> rank(nblocks), per_colour(ncolours + 1, 0);
  for (int64_t b = 0; b < nblocks; ++b) ++per_colour[colour[b] + 1];
  for (int c = 0; c < ncolours; ++c) per_colour[c + 1] += per_colour[c];
  for (int64_t b = 0; b < nblocks; ++b) rank[b] = per_colour[colour[b]]++;
  return rank;
}

// Each cell's block; the cells bucketed by the rank of their block, each bucket
// in Morton order (`cells`, with `block_start` into it).
void bucket_cells(const CellList& cl, const BlockGrid& g, const std::vector<int64_t>& rank,
                  std::vector<int64_t>& cells, std::vector<int64_t>& block_start) {
  const int* nb = g.blocks;
  const int64_t nc = cl.ncells(), nblocks = g.count();
  std::vector<int64_t> block_of(nc);
  for (int64_t c = 0; c < nc; ++c) {
    int cc[3];
    cl.cell_coords(c, cc);
    int64_t b = 0;
    for (int k = 2; k >= 0; --k) b = b * nb[k] + (int64_t)cc[k] * nb[k] / cl.ncell[k];
    block_of[c] = rank[b];
  }
  std::vector<int64_t> count(nblocks + 1, 0);
  for (int64_t c = 0; c < nc; ++c) ++count[block_of[c] + 1];
  for (int64_t r = 0; r < nblocks; ++r) count[r + 1] += count[r];
  block_start = count;
  cells.resize(nc);
  for (int64_t c : cl.morton) cells[count[block_of[c]]++] = c;
}

// Neighbours by rank: the blocks fewer than k blocks away along every axis of k
// colours, which may add to the same particles (on an axis of few blocks some
// offsets name the same block); each block lists those of a later colour.
void link_later_blocks(const BlockGrid& g, const std::vector<int>& colour, const std::vector<int64_t>& rank,
                       ForceBlocks& fb) {
  const int* nb = g.blocks;
  const int64_t nblocks = g.count();
  std::vector<std::vector<int64_t>> later_of(nblocks);
  fb.earlier_count.assign(nblocks, 0);
  int reach[3];
  for (int k = 0; k < 3; ++k) reach[k] = g.colours[k] - 1;
  std::vector<int64_t> around;
  for (int64_t b = 0; b < nblocks; ++b) {
    int bc[3];
    g.coords_of(b, bc);
    around.clear();
    for (int dz = -reach[2]; dz <= reach[2]; ++dz)
      for (int dy = -reach[1]; dy <= reach[1]; ++dy)
        for (int dx = -reach[0]; dx <= reach[0]; ++dx) {
          const int d[3] = {dx, dy, dz};
          int64_t o = 0;
          for (int k = 2; k >= 0; --k) o = o * nb[k] + (bc[k] + d[k] + nb[k]) % nb[k];
          if (colour[o] > colour[b]) around.push_back(o);
        }
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    for (int64_t o : around) {
      later_of[rank[b]].push_back(rank[o]);
      ++fb.earlier_count[rank[o]];
    }
  }
  fb.later_start.assign(1, 0);
  fb.later.clear();
  for (const auto& l : later_of) {
    fb.later.insert(fb.later.end(), l.begin(), l.end());
    fb.later_start.push_back((int64_t)fb.later.size());
  }
}
}  // namespace

void ForceBlocks::plan(const CellList& cl, double H_max) {
  usable = false;
  AxisPlan ax[3];
  auto total_blocks = [&] { return (int64_t)ax[0].blocks * ax[1].blocks * ax[2].blocks; };
  for (int k = 0; k < cl.dim; ++k) ax[k] = axis_plan(cl.ncell[k], cl.width[k], H_max, cl.skin, 2);
  if (total_blocks() < FEW_BLOCKS)
    for (int k = 0; k < cl.dim; ++k) {
      const AxisPlan three = axis_plan(cl.ncell[k], cl.width[k], H_max, cl.skin, 3);
      if (three.blocks > ax[k].blocks) ax[k] = three;
    }
  H_split = std::min({ax[0].H_split, ax[1].H_split, ax[2].H_split});
  int nb[3], ncol[3], shape[9];
  for (int k = 0; k < 3; ++k) {
    nb[k] = ax[k].blocks;
    ncol[k] = ax[k].colours;
    shape[k] = cl.ncell[k], shape[3 + k] = nb[k], shape[6 + k] = ncol[k];
  }
  const int ncolours = colours = ncol[0] * ncol[1] * ncol[2];
  const int64_t nblocks = total_blocks();
  if (ncolours == 1 || !(H_split > 0) || nblocks < MIN_BLOCKS_PER_COLOUR * ncolours) return;
  usable = true;
  for (int k = 0; k < 3; ++k) width_[k] = cl.width[k];
  skin_ = cl.skin;
  split_ = H_split;
  // The blocks depend on the grid and the blocks and colours along each axis only:
  // the same as the last plan's at most full passes (only H_split moves).
  if (std::equal(shape, shape + 9, shape_)) return;
  std::copy(shape, shape + 9, shape_);
  const BlockGrid grid{{nb[0], nb[1], nb[2]}, {ncol[0], ncol[1], ncol[2]}};
  const std::vector<int> colour = block_colours(grid);
  const std::vector<int64_t> rank = ranks_by_colour(colour, ncolours);
  bucket_cells(cl, grid, rank, cells, block_start);
  link_later_blocks(grid, colour, rank, *this);
}

int64_t ForceBlocks::unordered_conflicts() const {
  const int64_t nblocks = blocks();
  if (nblocks <= 0) return -1;
  const int* ncell = shape_;
  // Each block's cells along each axis: a run [lo, lo + len) of the periodic grid.
  std::vector<std::array<int, 6>> span(nblocks);
  for (int64_t b = 0; b < nblocks; ++b) {
    int lo[3] = {ncell[0], ncell[1], ncell[2]}, hi[3] = {-1, -1, -1};
    for (int64_t t = block_start[b]; t < block_start[b + 1]; ++t) {
      const int64_t c = cells[t];
      const int cc[3] = {(int)(c % ncell[0]), (int)((c / ncell[0]) % ncell[1]), (int)(c / ((int64_t)ncell[0] * ncell[1]))};
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], cc[k]), hi[k] = std::max(hi[k], cc[k]);
    }
    for (int k = 0; k < 3; ++k) span[b][k] = lo[k], span[b][3 + k] = hi[k] - lo[k] + 1;
  }
  std::set<std::pair<int64_t, int64_t>> edges;
  for (int64_t b = 0; b < nblocks; ++b)
    for (int64_t t = later_start[b]; t < later_start[b + 1]; ++t) edges.insert({std::min(b, later[t]), std::max(b, later[t])});
  const double reach = 2.0 * (split_ + skin_);
  int64_t bad = 0;
  for (int64_t a = 0; a < nblocks; ++a)
    for (int64_t b = a + 1; b < nblocks; ++b) {
      bool near = true;
      for (int k = 0; k < 3 && near; ++k) {
        const int n = ncell[k];
        // Whole cells between the two runs, the shorter way round the periodic axis.
        const int ahead = ((span[b][k] - span[a][k]) % n + n) % n, behind = ((span[a][k] - span[b][k]) % n + n) % n;
        const int gap = std::min(ahead - span[a][3 + k], behind - span[b][3 + k]);
        near = gap * width_[k] < reach;
      }
      bad += near && !edges.count({a, b});
    }
  return bad;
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
  // A short spin, then the core given up: the block awaited may be running on a
  // thread the system has taken off its core (another process's work, or this
  // waiter itself sharing the core), and a waiter that spun on held that thread
  // back (the 3D tube's force pass 4x slower on 2 threads beside another job).
  int64_t b;
  for (int waits = 0; (b = ready_[k].load(std::memory_order_acquire)) < 0; ++waits) {
    if (waits < 200) {
#if defined(__x86_64__)
      __builtin_ia32_pause();
#endif
    } else if (waits < 400) {
      std::this_thread::yield();
    } else {
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
  }
  return b;
}

void BlockQueue::done(int64_t b) {
  // acq_rel: the last neighbour done makes every earlier one's sums visible to the next block's thread.
  for (int64_t t = fb_.later_start[b]; t < fb_.later_start[b + 1]; ++t)
    if (waiting_[fb_.later[t]].fetch_sub(1, std::memory_order_acq_rel) == 1) push(fb_.later[t]);
}

}  // namespace sph
