// Blocks of cells for the symmetric force pass, coloured by the parity of their
// block coordinates: two blocks of one colour are at least one block apart along
// some axis, so no particle lies within H_split of both. The pass handles each
// pair (i, j) once, from the particle with the larger support, and adds its
// terms to both; the blocks of one colour can then run on any threads at once,
// each adding to particles no other block of its colour touches. Each block runs
// on one thread, in a fixed order, and the colours one after another, so every
// particle's sums are added in the same order whatever the number of threads.
#pragma once
#include <cstdint>
#include <vector>

#include "cells.hpp"

namespace sph {

struct ForceBlocks {
  std::vector<int64_t> cells;         // the cells of each block in turn, each block's in Morton order
  std::vector<int64_t> block_start;   // into cells (blocks + 1), blocks grouped by colour
  std::vector<int64_t> colour_start;  // into the blocks (colours + 1)
  // A particle whose support is at most H_split is handled within its block; the
  // few larger ones after every colour, in index order, on one thread.
  double H_split = 0;
  // False where the grid is too coarse for enough blocks of a colour (a thin
  // tube, a small run): the pass then sums each particle's own pairs instead.
  bool usable = false;

  // Plan for this cell list and largest support H_max; depends on the geometry
  // only (never on the thread count), so any thread count gives the same bits.
  void plan(const CellList& cells, double H_max);
  int64_t blocks() const { return (int64_t)block_start.size() - 1; }
  int colours() const { return (int)colour_start.size() - 1; }
};

}  // namespace sph
