// AVX2's stand-in for a compress store: the hit lanes of a vector moved to the
// front of an output, from a table of permutations by hit mask.
#pragma once
#include <cstdint>

#ifdef __AVX2__
#include <immintrin.h>
#endif

namespace sph {

#ifdef __AVX2__
// AVX2 has no compress: for each 4-bit hit mask, the permutation that moves the
// hit lanes to the front (of 4 doubles as 8 floats, and of 4 32-bit indices).
struct CompressTable {
  alignas(32) int32_t doubles[16][8];
  alignas(16) int32_t words[16][4];
  constexpr CompressTable() : doubles(), words() {
    for (int m = 0; m < 16; ++m) {
      int n = 0;
      for (int l = 0; l < 4; ++l)
        if (m & (1 << l)) {
          doubles[m][2 * n] = 2 * l;
          doubles[m][2 * n + 1] = 2 * l + 1;
          words[m][n] = l;
          ++n;
        }
    }
  }
};
inline constexpr CompressTable COMPRESS{};

// The lanes a 4-bit mask selects, stored to the front of an output: all 4 lanes
// are written, so the output needs room for 4 past its last entry.
struct Compress4 {
  __m256i doubles;
  __m128i words;
  explicit Compress4(int mask)
      : doubles(_mm256_load_si256((const __m256i*)COMPRESS.doubles[mask])),
        words(_mm_load_si128((const __m128i*)COMPRESS.words[mask])) {}
  void store(double* out, __m256d v) const {
    _mm256_storeu_pd(out, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), doubles)));
  }
  void store(uint32_t* out, __m128i v) const {
    _mm_storeu_si128((__m128i*)out, _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(v), words)));
  }
};
#endif

}  // namespace sph
