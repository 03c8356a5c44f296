// The particles around one cell, copied into contiguous arrays once for all the
// cell's particles: each particle's search is then a loop over flat arrays the
// compiler vectorises, not a walk through cells and scattered positions.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "neighbours/cells.hpp"
#include "simd/compress.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define SPH_SELECT_AVX512 1
#elif defined(__AVX2__)
#include <immintrin.h>
#define SPH_SELECT_AVX2 1
#endif

namespace sph {

// The squared distance between boxes a and b along the first dim axes (0 if they overlap).
inline double box_gap2(const double* alo, const double* ahi, const double* blo, const double* bhi, int dim) {
  double gap2 = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double g = std::max({0.0, blo[k] - ahi[k], alo[k] - bhi[k]});
    gap2 += g * g;
  }
  return gap2;
}

struct CellBatch {
  // One near cell: its slice of the arrays, its periodic shift and extent.
  struct Segment {
    int64_t begin, end;
    int64_t slab[CellList::XBINS + 1];  // where each x slab of the cell starts (slab[XBINS] = end)
    double slabs_per_x;                  // XBINS / the cell's width along x
    double shift[3];
    double lo[3], hi[3];
    // The entries [first, last) of the x slabs within reach of a point with x in
    // [xlo, xhi]: a particle's x is within skin of its slab at the build (a hair
    // more for the rounding of the shifted frame), and reach includes the skin.
    void slab_range(double xlo, double xhi, double reach, int64_t& first, int64_t& last) const {
      const int top = CellList::XBINS - 1;
      const double span = reach * slabs_per_x + 1e-9;
      const int b0 = std::min(std::max((int)std::floor((xlo - lo[0]) * slabs_per_x - span), 0), top);
      const int b1 = std::min(std::max((int)std::floor((xhi - lo[0]) * slabs_per_x + span), 0), top);
      first = slab[b0];
      last = slab[b1 + 1];
    }
  };
  std::vector<Segment> segments;
  std::vector<int32_t> in_reach;             // the segments select() looks at (focus())
  double radius = 0;                         // every particle within this of the cell's members is here
  double skin = 0;                           // the cell list's skin when built
  std::vector<uint32_t> j;                   // particle index
  std::vector<double> x, y, z;               // unshifted positions
  std::vector<double> h;                     // supports (when build is given them)
  std::vector<CellList::Near> near;          // scratch for cells_near

  int64_t size() const { return (int64_t)j.size(); }

  // The candidates a few nearby particles share: every batch entry within R of
  // their bounding box (a hair more, for rounding), each with its segment's shift
  // and particle index, in batch order. A member's search of these finds what
  // select() finds, in the same order, from a few times fewer entries than the
  // cell's segments hold.
  struct Group {
    double R = 0;
    double lo[3], hi[3];
    int64_t n = 0;
    // Whether any entry is a periodic image: most groups are not, and then
    // carry no shifts (x - 0.0 is x: the same bits without them).
    bool shifted = false;
    std::vector<uint32_t> j;  // particle index
    std::vector<double> x, y, z, sx, sy, sz;  // sx, sy, sz only when shifted
  };
  std::vector<Group> groups;
  std::vector<int8_t> group_of;  // per slot of the focused cell: its group, or -1
  struct Span { int32_t segment; int64_t begin, end; };
  std::vector<Span> spans;       // fill_group's scratch: the slabs a group takes from each segment

  // Splits the particles of cell c with keep(i) into the 2^dim parts of the cell
  // (by the side of its centre they are on) and gives each part the candidates of
  // its members' searches of radius(i) or less. Call after focus(c). Returns
  // false, making no groups, when the cell keeps too few particles to pay for them.
  template <typename Keep, typename Radius>
  bool make_groups(const CellList& cells, const Vec3Array& pos, int64_t c, Keep keep, Radius radius) {
    const int dim = cells.dim, parts = 1 << dim;
    const int64_t b = cells.start[c], e = cells.start[c + 1];
    group_of.assign(e - b, -1);
    int64_t kept = 0;
    for (int64_t q = b; q < e; ++q) kept += keep(cells.index[q]) ? 1 : 0;
    if (kept < 4 * parts) return false;
    int cc[3];
    cells.cell_coords(c, cc);
    double mid[3];
    for (int a = 0; a < 3; ++a) mid[a] = -0.5 * cells.box[a] + (cc[a] + 0.5) * cells.width[a];
    if ((int)groups.size() < parts) groups.resize(parts);
    for (int g = 0; g < parts; ++g) {
      groups[g].R = 0;
      for (int a = 0; a < 3; ++a) { groups[g].lo[a] = INFINITY; groups[g].hi[a] = -INFINITY; }
    }
    for (int64_t q = b; q < e; ++q) {
      const int64_t i = cells.index[q];
      if (!keep(i)) continue;
      const double* xi = &pos(i, 0);
      int g = 0;
      for (int a = 0; a < dim; ++a) g |= (xi[a] >= mid[a]) << a;
      group_of[q - b] = (int8_t)g;
      Group& G = groups[g];
      G.R = std::max(G.R, radius(i));
      for (int a = 0; a < 3; ++a) { G.lo[a] = std::min(G.lo[a], xi[a]); G.hi[a] = std::max(G.hi[a], xi[a]); }
    }
    double L = 0;
    for (int a = 0; a < dim; ++a) L = std::max(L, cells.box[a]);
    for (int g = 0; g < parts; ++g)
      if (groups[g].R > 0) fill_group(groups[g], dim, L);
    return true;
  }

  // Every particle within `radius` of any particle listed in cell `c` (with its
  // fBall if given). Listed particles are within skin of their cells, so the
  // cells within radius + 2 skin are walked and particles kept within radius + skin.
  void build(const CellList& cells, const Vec3Array& pos, int64_t c, double radius_,
             const double* fball = nullptr) {
    int cc[3];
    cells.cell_coords(c, cc);
    build(cells, pos, cc, cc, radius_, fball);
  }

  // The same for the particles of a block of cells lo..hi (grid coordinates,
  // inclusive): one batch serves every cell of the block, so its copying is
  // shared by more particles, while each search still skips the segments (cells)
  // out of its own reach.
  void build(const CellList& cells, const Vec3Array& pos, const int* lo, const int* hi, double radius_,
             const double* fball = nullptr) {
    radius = radius_;
    skin = cells.skin;
    const double walk = cells.walk(radius), keep = radius + skin;
    cells.cells_near(lo, hi, walk, near);  // the cells Drift::need notes
    double clo[3], chi[3];
    for (int k = 0; k < 3; ++k) {
      clo[k] = -0.5 * cells.box[k] + lo[k] * cells.width[k];
      chi[k] = -0.5 * cells.box[k] + (hi[k] + 1) * cells.width[k];
    }
    // A hair beyond: rounding in the shifted coordinates must not drop a pair.
    const double keep2 = keep * keep * (1.0 + 1e-12);
    segments.clear();
    int64_t room = 0;
    for (const CellList::Near& nc : near) room += cells.start[nc.cell + 1] - cells.start[nc.cell];
    j.resize(room); x.resize(room); y.resize(room); z.resize(room);
    if (fball) h.resize(room);
    int64_t n = 0;
    for (const CellList::Near& nc : near) {
      double gap2 = 0.0, far2 = 0.0;  // distances of the near cell's nearest and farthest points to the block's box
      for (int k = 0; k < cells.dim; ++k) {
        const double g = std::max({0.0, nc.lo[k] - chi[k], clo[k] - nc.hi[k]});
        const double f = std::max({0.0, clo[k] - nc.lo[k], nc.hi[k] - chi[k]});
        gap2 += g * g;
        far2 += f * f;
      }
      if (gap2 >= walk * walk) continue;
      const int64_t b = cells.start[nc.cell], e = cells.start[nc.cell + 1];
      if (b == e) continue;
      Segment s;
      s.begin = n;
      // A near cell only partly in reach (the corners of a 3x3x3 block, the outer
      // layer of 5x5x5) keeps only its particles within reach of the block's box.
      const bool whole = std::sqrt(far2) + skin < keep * (1.0 - 1e-12);
      bool test[3];
      for (int k = 0; k < 3; ++k) test[k] = k < cells.dim;
      const int64_t* slab_start = &cells.sub_start[nc.cell * CellList::XBINS];
      for (int sb = 0; sb < CellList::XBINS; ++sb) {
        s.slab[sb] = n;
        for (int64_t q = slab_start[sb]; q < slab_start[sb + 1]; ++q) {
          const int64_t pj = cells.index[q];
          const double px = pos(pj, 0), py = pos(pj, 1), pz = pos(pj, 2);
          bool keep = true;
          if (!whole) {
            const double pk[3] = {px, py, pz};
            double g2 = 0.0;
            for (int k = 0; k < 3; ++k) {
              const double xk = pk[k] + nc.shift[k];
              const double g = !test[k] ? 0.0 : (xk < clo[k] ? clo[k] - xk : (xk > chi[k] ? xk - chi[k] : 0.0));
              g2 += g * g;
            }
            keep = g2 < keep2;
          }
          j[n] = (uint32_t)pj; x[n] = px; y[n] = py; z[n] = pz;
          if (fball) h[n] = fball[pj];
          n += keep;
        }
      }
      s.slab[CellList::XBINS] = n;
      s.end = n;
      if (s.end == s.begin) continue;
      for (int k = 0; k < 3; ++k) { s.shift[k] = nc.shift[k]; s.lo[k] = nc.lo[k]; s.hi[k] = nc.hi[k]; }
      s.slabs_per_x = CellList::XBINS / (s.hi[0] - s.lo[0]);
      segments.push_back(s);
    }
    j.resize(n); x.resize(n); y.resize(n); z.resize(n);
    if (fball) h.resize(n);
    in_reach.resize(segments.size());
    for (size_t k = 0; k < segments.size(); ++k) in_reach[k] = (int32_t)k;
  }

  // Limit select() to the segments that can hold neighbours of cell c's
  // particles (within radius + 2 skin of its box), so a search from a cell of a
  // block does not test the segments on the block's far side one by one.
  void focus(const CellList& cells, int64_t c) {
    int cc[3];
    cells.cell_coords(c, cc);
    const double walk = radius + 2 * skin;
    in_reach.clear();
    double lo[3], hi[3];  // the cell's box
    for (int a = 0; a < 3; ++a) {
      lo[a] = -0.5 * cells.box[a] + cc[a] * cells.width[a];
      hi[a] = lo[a] + cells.width[a];
    }
    for (size_t k = 0; k < segments.size(); ++k)
      if (box_gap2(lo, hi, segments[k].lo, segments[k].hi, cells.dim) < walk * walk) in_reach.push_back((int32_t)k);
  }

  // select() for a member of group G (R <= G.R): the same entries, d and r2, bit
  // for bit, in the same order; their particle indices (not batch entries) in out_j.
  int64_t select_group(const Group& G, const double* xi, double R, uint32_t* out_j, double* out_dx,
                       double* out_dy, double* out_dz, double* out_r2) const {
    return G.shifted ? select_group_in<true>(G, xi, R, out_j, out_dx, out_dy, out_dz, out_r2)
                     : select_group_in<false>(G, xi, R, out_j, out_dx, out_dy, out_dz, out_r2);
  }

  template <bool SHIFTED>
  int64_t select_group_in(const Group& G, const double* xi, double R, uint32_t* out_j, double* out_dx,
                          double* out_dy, double* out_dz, double* out_r2) const {
    const double R2 = R * R;
    const double x0 = xi[0], y0 = xi[1], z0 = xi[2];
    const int64_t m = G.n;
    const uint32_t* gj = G.j.data();  // (raw pointers: see fill_group)
    const double *gx = G.x.data(), *gy = G.y.data(), *gz = G.z.data();
    const double *gsx = G.sx.data(), *gsy = G.sy.data(), *gsz = G.sz.data();
    int64_t n = 0;
#ifdef __AVX2__  // (AVX-512 machines too: no wider version is written)
    // The test four at a time into a hit mask of 64 entries, then the hits alone
    // copied, their d and r^2 computed again by the scalar loop's operations (its
    // bits): a quarter of the entries are hits, and storing every entry's lanes
    // through a permutation cost more than the test.
    const __m256d X0 = _mm256_set1_pd(x0), Y0 = _mm256_set1_pd(y0), Z0 = _mm256_set1_pd(z0);
    const __m256d RR = _mm256_set1_pd(R2);
    const int64_t whole = m & ~int64_t(3);
    for (int64_t e0 = 0; e0 < whole; e0 += 64) {
      const int64_t e1 = std::min(e0 + 64, whole);
      uint64_t hits = 0;
      for (int64_t e = e0; e < e1; e += 4) {
        __m256d dx = _mm256_sub_pd(X0, _mm256_loadu_pd(gx + e));
        __m256d dy = _mm256_sub_pd(Y0, _mm256_loadu_pd(gy + e));
        __m256d dz = _mm256_sub_pd(Z0, _mm256_loadu_pd(gz + e));
        if (SHIFTED) {
          dx = _mm256_sub_pd(dx, _mm256_loadu_pd(gsx + e));
          dy = _mm256_sub_pd(dy, _mm256_loadu_pd(gsy + e));
          dz = _mm256_sub_pd(dz, _mm256_loadu_pd(gsz + e));
        }
        const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                         _mm256_mul_pd(dz, dz));
        hits |= (uint64_t)_mm256_movemask_pd(_mm256_cmp_pd(r2, RR, _CMP_LT_OQ)) << (e - e0);
      }
      for (; hits; hits &= hits - 1) {
        const int64_t e = e0 + __builtin_ctzll(hits);
        double dx = x0 - gx[e], dy = y0 - gy[e], dz = z0 - gz[e];
        if (SHIFTED) { dx -= gsx[e]; dy -= gsy[e]; dz -= gsz[e]; }
        out_j[n] = gj[e]; out_dx[n] = dx; out_dy[n] = dy; out_dz[n] = dz; out_r2[n] = dx * dx + dy * dy + dz * dz;
        ++n;
      }
    }
    const int64_t first = whole;
#else
    const int64_t first = 0;
#endif
    for (int64_t e = first; e < m; ++e) {
      double dx = x0 - gx[e], dy = y0 - gy[e], dz = z0 - gz[e];
      if (SHIFTED) { dx -= gsx[e]; dy -= gsy[e]; dz -= gsz[e]; }
      const double r2 = dx * dx + dy * dy + dz * dz;  // = norm2(d)
      out_j[n] = gj[e]; out_dx[n] = dx; out_dy[n] = dy; out_dz[n] = dz; out_r2[n] = r2;
      n += r2 < R2;
    }
    return n;
  }

  // Whether hit(k, r2) holds for a batch entry k closer than R to point xi
  // (R <= radius), testing entries in select()'s order with its r2 and stopping
  // at the first: a yes-or-no search that ends early where a hit is likely.
  template <typename Hit>
  bool any_within(const double* xi, double R, int dim, Hit hit) const {
    const double R2 = R * R, x0 = xi[0], y0 = xi[1], z0 = xi[2];
    return scan_reach(xi, R, dim, [&](const Segment& s, int64_t begin, int64_t end) {
      const double sx = s.shift[0], sy = s.shift[1], sz = s.shift[2];
      for (int64_t k = begin; k < end; ++k) {
        const double dx = (x0 - x[k]) - sx, dy = (y0 - y[k]) - sy, dz = (z0 - z[k]) - sz;
        const double r2 = dx * dx + dy * dy + dz * dz;  // = norm2(d), as select() has it
        if (r2 < R2 && hit(k, r2)) return true;
      }
      return false;
    });
  }

  // The batch entries k closer than R to point xi (R <= radius), in batch order,
  // with d = x_i - x_j (minimum image, computed as (x_i - x_j) - shift so that it
  // is bit for bit what separation() gives) and r2 = norm2(d). Returns their number.
  // simd = false takes the scalar loop where the vector one exists (tests compare them).
  int64_t select(const double* xi, double R, int dim, uint32_t* out_k, double* out_dx, double* out_dy,
                 double* out_dz, double* out_r2, bool simd = true) const {
    const double R2 = R * R;
    int64_t n = 0;
    scan_reach(xi, R, dim, [&](const Segment& s, int64_t begin, int64_t end) __attribute__((always_inline)) {
      n = select_shifted(xi, R2, s, begin, end, n, out_k, out_dx, out_dy, out_dz, out_r2, simd);
      return false;
    });
    return n;
  }

  // fn(segment, begin, end) for the entries of the focused segments that can lie
  // within R of point xi: the segments within reach, and in each only the x slabs
  // within reach (a segment's particles are within skin of its cell). Stops, and
  // returns true, when fn does. Forced inline: through the lambda GCC otherwise
  // compiled select() into more instructions.
  template <typename Fn>
  __attribute__((always_inline)) bool scan_reach(const double* xi, double R, int dim, Fn fn) const {
    const double reach = R + skin;
    for (const int32_t sk : in_reach) {
      const Segment& s = segments[sk];
      if (box_gap2(xi, xi, s.lo, s.hi, dim) >= reach * reach) continue;
      int64_t begin, end;
      s.slab_range(xi[0], xi[0], reach, begin, end);
      if (begin != end && fn(s, begin, end)) return true;
    }
    return false;
  }

 private:
  mutable std::vector<double> r2_all;  // scratch of select()

  // G's candidates from the focused segments: those of the x slabs and entries
  // within G.R of its box, where a member's select() would look.
  void fill_group(Group& G, int dim, double L) {
    const double reach = G.R + skin;
    // A hair beyond R: the box test adds x_j + shift where the members' tests
    // subtract, and the two round differently.
    const double keep = G.R * (1.0 + 1e-9) + 1e-9 * L, keep2 = keep * keep;
    int64_t room = 0;
    G.shifted = false;
    spans.clear();
    for (const int32_t sk : in_reach) {
      const Segment& s = segments[sk];
      if (box_gap2(G.lo, G.hi, s.lo, s.hi, dim) >= reach * reach) continue;
      // Every slab select() scans for a member anywhere in the box.
      Span sp{sk, 0, 0};
      s.slab_range(G.lo[0], G.hi[0], reach, sp.begin, sp.end);
      spans.push_back(sp);
      room += sp.end - sp.begin;
      // Any shift but +0.0 (d - -0.0 is not d at d = -0.0).
      for (int k = 0; k < 3; ++k) G.shifted |= s.shift[k] != 0.0 || std::signbit(s.shift[k]);
    }
    const size_t need = room + 4;  // the vector loop stores 4 past its last entry
    if (G.j.size() < need) {
      for (auto* a : {&G.x, &G.y, &G.z}) a->resize(need);
      G.j.resize(need);
    }
    if (G.shifted && G.sx.size() < need)
      for (auto* a : {&G.sx, &G.sy, &G.sz}) a->resize(need);
    // Raw pointers: the vector stores may alias anything, and through G's
    // vectors each store would reload their data pointers.
    uint32_t* out_j = G.j.data();
    double *out_x = G.x.data(), *out_y = G.y.data(), *out_z = G.z.data();
    double *out_sx = G.sx.data(), *out_sy = G.sy.data(), *out_sz = G.sz.data();
    const uint32_t* bj = j.data();
    const double *bx = x.data(), *by = y.data(), *bz = z.data();
    int64_t n = 0;
    for (const Span& sp : spans) {
      const Segment& s = segments[sp.segment];
      int64_t e = sp.begin;
      const int64_t end = sp.end;
      const double sx = s.shift[0], sy = s.shift[1], sz = s.shift[2];
#ifdef __AVX2__
      // Four at a time, the kept entries moved to the front by the table
      // permutation (the arrays have room for 4 past the last).
      const __m256d SX = _mm256_set1_pd(sx), SY = _mm256_set1_pd(sy), SZ = _mm256_set1_pd(sz);
      const __m256d LX = _mm256_set1_pd(G.lo[0]), LY = _mm256_set1_pd(G.lo[1]), LZ = _mm256_set1_pd(G.lo[2]);
      const __m256d HX = _mm256_set1_pd(G.hi[0]), HY = _mm256_set1_pd(G.hi[1]), HZ = _mm256_set1_pd(G.hi[2]);
      const __m256d K2 = _mm256_set1_pd(keep2), zero = _mm256_setzero_pd();
      for (; e + 4 <= end; e += 4) {
        const __m256d ex = _mm256_loadu_pd(bx + e), ey = _mm256_loadu_pd(by + e), ez = _mm256_loadu_pd(bz + e);
        const __m256d px = _mm256_add_pd(ex, SX), py = _mm256_add_pd(ey, SY), pz = _mm256_add_pd(ez, SZ);
        const __m256d gx = _mm256_max_pd(_mm256_max_pd(_mm256_sub_pd(LX, px), _mm256_sub_pd(px, HX)), zero);
        const __m256d gy = _mm256_max_pd(_mm256_max_pd(_mm256_sub_pd(LY, py), _mm256_sub_pd(py, HY)), zero);
        const __m256d gz = _mm256_max_pd(_mm256_max_pd(_mm256_sub_pd(LZ, pz), _mm256_sub_pd(pz, HZ)), zero);
        const __m256d g2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(gx, gx), _mm256_mul_pd(gy, gy)),
                                         _mm256_mul_pd(gz, gz));
        const int in = _mm256_movemask_pd(_mm256_cmp_pd(g2, K2, _CMP_LT_OQ));
        const Compress4 kept(in);
        kept.store(out_x + n, ex); kept.store(out_y + n, ey); kept.store(out_z + n, ez);
        kept.store(out_j + n, _mm_loadu_si128((const __m128i*)(bj + e)));
        if (G.shifted) {
          _mm256_storeu_pd(out_sx + n, SX); _mm256_storeu_pd(out_sy + n, SY); _mm256_storeu_pd(out_sz + n, SZ);
        }
        n += __builtin_popcount((unsigned)in);
      }
#endif
      for (; e < end; ++e) {
        const double px = bx[e] + sx, py = by[e] + sy, pz = bz[e] + sz;
        const double gx = std::max({0.0, G.lo[0] - px, px - G.hi[0]});
        const double gy = std::max({0.0, G.lo[1] - py, py - G.hi[1]});
        const double gz = std::max({0.0, G.lo[2] - pz, pz - G.hi[2]});
        out_j[n] = bj[e];
        out_x[n] = bx[e]; out_y[n] = by[e]; out_z[n] = bz[e];
        if (G.shifted) { out_sx[n] = sx; out_sy[n] = sy; out_sz[n] = sz; }
        n += gx * gx + gy * gy + gz * gz < keep2;
      }
    }
    G.n = n;
  }

  // The hits of one segment (the image at its shift), appended at n; the output arrays have room for 8 more than the batch.
  int64_t select_shifted(const double* xi, double R2, const Segment& s, int64_t begin, int64_t end, int64_t n,
                         uint32_t* out_k, double* out_dx, double* out_dy, double* out_dz, double* out_r2,
                         bool simd) const {
#ifdef SPH_SELECT_AVX512
    if (!simd) return select_shifted_scalar(xi, R2, s, begin, end, n, out_k, out_dx, out_dy, out_dz, out_r2);
    const double x0 = xi[0], y0 = xi[1], z0 = xi[2];
    const double sx = s.shift[0], sy = s.shift[1], sz = s.shift[2];
    const double* xs = x.data();
    const double* ys = y.data();
    const double* zs = z.data();
    // Eight at a time, the hits compressed into place: the same operations in the
    // same order as the scalar loop, so the same bits.
    const __m512d X0 = _mm512_set1_pd(x0), Y0 = _mm512_set1_pd(y0), Z0 = _mm512_set1_pd(z0);
    const __m512d SX = _mm512_set1_pd(sx), SY = _mm512_set1_pd(sy), SZ = _mm512_set1_pd(sz);
    const __m512d RR = _mm512_set1_pd(R2);
    __m256i idx = _mm256_add_epi32(_mm256_set1_epi32((int)begin), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    const __m256i eight = _mm256_set1_epi32(8);
    for (int64_t k = begin; k < end; k += 8) {
      const int64_t left = end - k;
      const __mmask8 live = left >= 8 ? (__mmask8)0xFF : (__mmask8)((1u << left) - 1);
      const __m512d dx = _mm512_sub_pd(_mm512_sub_pd(X0, _mm512_maskz_loadu_pd(live, xs + k)), SX);
      const __m512d dy = _mm512_sub_pd(_mm512_sub_pd(Y0, _mm512_maskz_loadu_pd(live, ys + k)), SY);
      const __m512d dz = _mm512_sub_pd(_mm512_sub_pd(Z0, _mm512_maskz_loadu_pd(live, zs + k)), SZ);
      const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                       _mm512_mul_pd(dz, dz));
      const __mmask8 hit = _mm512_mask_cmp_pd_mask(live, r2, RR, _CMP_LT_OQ);
      _mm512_storeu_pd(out_dx + n, _mm512_maskz_compress_pd(hit, dx));
      _mm512_storeu_pd(out_dy + n, _mm512_maskz_compress_pd(hit, dy));
      _mm512_storeu_pd(out_dz + n, _mm512_maskz_compress_pd(hit, dz));
      _mm512_storeu_pd(out_r2 + n, _mm512_maskz_compress_pd(hit, r2));
      _mm256_storeu_si256((__m256i*)(out_k + n), _mm256_maskz_compress_epi32(hit, idx));
      n += __builtin_popcount((unsigned)hit);
      idx = _mm256_add_epi32(idx, eight);
    }
#elif defined(SPH_SELECT_AVX2)
    if (!simd) return select_shifted_scalar(xi, R2, s, begin, end, n, out_k, out_dx, out_dy, out_dz, out_r2);
    const double* xs = x.data();
    const double* ys = y.data();
    const double* zs = z.data();
    // Four at a time, the hits moved to the front by a table permutation and
    // stored whole (the output has room): the scalar loop's operations, its bits.
    const __m256d X0 = _mm256_set1_pd(xi[0]), Y0 = _mm256_set1_pd(xi[1]), Z0 = _mm256_set1_pd(xi[2]);
    const __m256d SX = _mm256_set1_pd(s.shift[0]), SY = _mm256_set1_pd(s.shift[1]), SZ = _mm256_set1_pd(s.shift[2]);
    const __m256d RR = _mm256_set1_pd(R2);
    __m128i idx = _mm_add_epi32(_mm_set1_epi32((int)begin), _mm_setr_epi32(0, 1, 2, 3));
    const __m128i four = _mm_set1_epi32(4);
    for (int64_t k = begin; k < end; k += 4) {
      const int64_t left = end - k;
      __m256d px, py, pz;
      int live = 0xF;
      if (left >= 4) {
        px = _mm256_loadu_pd(xs + k); py = _mm256_loadu_pd(ys + k); pz = _mm256_loadu_pd(zs + k);
      } else {
        live = (1 << left) - 1;
        const __m256i lanes = _mm256_cmpgt_epi64(_mm256_set1_epi64x(left), _mm256_setr_epi64x(0, 1, 2, 3));
        px = _mm256_maskload_pd(xs + k, lanes); py = _mm256_maskload_pd(ys + k, lanes); pz = _mm256_maskload_pd(zs + k, lanes);
      }
      const __m256d dx = _mm256_sub_pd(_mm256_sub_pd(X0, px), SX);
      const __m256d dy = _mm256_sub_pd(_mm256_sub_pd(Y0, py), SY);
      const __m256d dz = _mm256_sub_pd(_mm256_sub_pd(Z0, pz), SZ);
      const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                       _mm256_mul_pd(dz, dz));
      const int hit = _mm256_movemask_pd(_mm256_cmp_pd(r2, RR, _CMP_LT_OQ)) & live;
      const Compress4 hits(hit);
      hits.store(out_dx + n, dx); hits.store(out_dy + n, dy); hits.store(out_dz + n, dz); hits.store(out_r2 + n, r2);
      hits.store(out_k + n, idx);
      n += __builtin_popcount((unsigned)hit);
      idx = _mm_add_epi32(idx, four);
    }
#else
    n = select_shifted_scalar(xi, R2, s, begin, end, n, out_k, out_dx, out_dy, out_dz, out_r2);
#endif
    return n;
  }

  int64_t select_shifted_scalar(const double* xi, double R2, const Segment& s, int64_t begin, int64_t end, int64_t n,
                                uint32_t* out_k, double* out_dx, double* out_dy, double* out_dz, double* out_r2) const {
    const double x0 = xi[0], y0 = xi[1], z0 = xi[2];
    const double sx = s.shift[0], sy = s.shift[1], sz = s.shift[2];
    const double* xs = x.data();
    const double* ys = y.data();
    const double* zs = z.data();
    if (r2_all.size() < j.size()) r2_all.resize(j.size());
    double* r2s = r2_all.data();
    const int64_t first = n;
    // Distances in a loop the compiler vectorises, then the hits picked out.
    for (int64_t k = begin; k < end; ++k) {
      const double dx = (x0 - xs[k]) - sx, dy = (y0 - ys[k]) - sy, dz = (z0 - zs[k]) - sz;
      r2s[k] = dx * dx + dy * dy + dz * dz;  // = norm2(d)
    }
    for (int64_t k = begin; k < end; ++k) {
      out_k[n] = (uint32_t)k;
      out_r2[n] = r2s[k];
      n += (r2s[k] < R2);
    }
    for (int64_t c = first; c < n; ++c) {
      const int64_t k = out_k[c];
      out_dx[c] = (x0 - xs[k]) - sx; out_dy[c] = (y0 - ys[k]) - sy; out_dz[c] = (z0 - zs[k]) - sz;
    }
    return n;
  }
};

}  // namespace sph
