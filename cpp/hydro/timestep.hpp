// Time-step criteria to rungs: the n with dDelta/2^n <= dt < dDelta/2^(n-1),
// clipped to iMaxRung - 1 (pkdgrav3's pkdDtToRungInverse takes n - 1, a step of
// up to twice the criterion); and the Saitoh & Makino (2009) neighbour limiter.
#pragma once
#include <cstdint>

#include "config.hpp"
#include "neighbours/cells.hpp"
#include "neighbours/lists.hpp"
#include "particles.hpp"

namespace sph {

// Finest rung the integer tick clock can represent.
constexpr int TICK_BITS = 40;
// The time of `ticks` of the 2^TICK_BITS ticks of a base step of dDelta. A
// product with 2^-TICK_BITS is exact, as ldexp is, and no libm call per particle.
constexpr double TICK = 1.0 / double(int64_t(1) << TICK_BITS);
inline double ticks_to_time(int64_t ticks, double dDelta) { return dDelta * ((double)ticks * TICK); }

int rung_limit(const Config& cfg);
int rung_from_dt(double dt, double dDelta, const Config& cfg);
// Raise rungs until every particle is within 2 of its neighbours' (all
// particles synchronised). Returns how many rungs were raised.
int64_t limit_rungs(Particles& p, const NeighbourLists& nb, const CellList& cells, const Config& cfg);

}  // namespace sph
