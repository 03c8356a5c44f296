// Whose density a substep needs: the particles its active ones' forces read.
#pragma once
#include "integrate/drift.hpp"
#include "neighbours/cells.hpp"
#include "particles.hpp"

namespace sph {

// Sets needs_density (and clears it elsewhere) for every particle within the
// support of an active particle or holding one in its own: r^2 < max(H_i, H_j)^2,
// the particles whose density the active ones' forces read. Needs cells.reach
// current. With a drift, the cells the marking reads are first brought to the current time.
void mark_density_needs(Particles& p, const CellList& cells, Drift* drift = nullptr);

}  // namespace sph
