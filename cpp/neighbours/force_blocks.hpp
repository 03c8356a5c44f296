// Blocks of cells for the symmetric force pass, coloured by their block coordinates
// modulo 2 (modulo 3 along the axes of a grid of few blocks, where blocks half as
// wide may reach a whole block): two blocks of one colour are one (two) blocks
// apart along some axis, so no particle lies within H_split of both. The pass handles each
// pair (i, j) once, from the particle with the larger support, and adds its
// terms to both; the blocks of one colour can then run on any threads at once,
// each adding to particles no other block of its colour touches. Each block runs
// on one thread, in a fixed order, and after its neighbours of earlier colours
// (the only blocks that add to the same particles), so every particle's sums are
// added in colour order whatever the number of threads.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "neighbours/cells.hpp"

namespace sph {

struct ForceBlocks {
  std::vector<int64_t> cells;         // the cells of each block in turn, each block's in Morton order
  std::vector<int64_t> block_start;   // into cells (blocks + 1), blocks grouped by colour
  // Each block's neighbours (the blocks that may add to the same particles) of
  // later colours, and its number of neighbours of earlier colours.
  std::vector<int64_t> later_start;  // into later (blocks + 1)
  std::vector<int64_t> later;
  std::vector<int32_t> earlier_count;
  // A particle whose support is at most H_split is handled within its block; the
  // few larger ones after every block, in index order, on one thread.
  double H_split = 0;
  // False where the grid is too coarse for enough blocks of a colour (a thin
  // tube, a small run): the pass then sums each particle's own pairs instead.
  bool usable = false;
  int colours = 0;  // 2 or 3 along each axis of several blocks

  // Plan for this cell list and largest support H_max; depends on the geometry
  // only (never on the thread count), so any thread count gives the same bits.
  void plan(const CellList& cells, double H_max);
  int64_t blocks() const { return (int64_t)block_start.size() - 1; }
  // A check of the last usable plan (-1: none yet), for the tests: pairs of blocks
  // that may add to one particle (their cells closer than 2 (H_split + skin) along
  // every axis) with no neighbour edge between them, which could then run at once.
  // 0 for a sound plan.
  int64_t unordered_conflicts() const;

 private:
  int shape_[9] = {};  // the grid, and the blocks and colours along each axis, of the last plan
  double width_[3] = {}, skin_ = 0, split_ = 0;  // the cell widths, skin and H_split of the last usable plan
};

// The blocks of a plan handed out to the threads of one pass: a block as soon as
// its neighbours of earlier colours are done, with no barrier between colours
// (one slow block held every thread at each colour's end). Blocks come out in the
// order they became ready, the blocks of the first colour first.
class BlockQueue {
 public:
  explicit BlockQueue(const ForceBlocks& fb);
  // The next block, waiting until one is ready; -1 once every block is handed out.
  int64_t next();
  // Block b is done: its later neighbours with nothing earlier left become ready.
  void done(int64_t b);

 private:
  void push(int64_t b);
  const ForceBlocks& fb_;
  const int64_t nblocks_;
  std::unique_ptr<std::atomic<int32_t>[]> waiting_;  // each block's earlier neighbours not yet done
  std::unique_ptr<std::atomic<int64_t>[]> ready_;    // blocks in the order they became ready (-1: not yet)
  std::atomic<int64_t> pushed_{0}, taken_{0};
};

}  // namespace sph
