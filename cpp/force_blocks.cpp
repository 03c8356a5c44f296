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
  usable = true;
}

}  // namespace sph
