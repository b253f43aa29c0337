// Internal to the AVX-512F kernel files (compiled with -mavx512f only): writing the first lanes
// of a vector with plain stores. AVX-512 masked stores on this project's AMD EPYC made layers
// that miss the cache up to 1.4x slower (measured, docs/PERFORMANCE.md), so a partial vector (a
// channel count that is not a multiple of 16) is written as pieces of 8, 4, 2 and 1 floats.
#pragma once

#include <immintrin.h>

#include <cstddef>

// GCC 12's _mm512_max_ps/_mm512_min_ps pass _mm512_undefined_ps() as the unused merge source,
// which -Wmaybe-uninitialized reports at every inlined call (a known false positive). Off for
// the AVX-512 kernel files that include this header (and only they do).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace p2cws::nn::avx512 {

// The first `lanes` of 16 set (all when lanes >= 16): for masked loads.
inline __mmask16 Lanes(size_t lanes) {
  return lanes >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << lanes) - 1);
}

// The first `lanes` (< 16) floats of x to out.
__attribute__((always_inline)) inline void StoreFirst(float* out, __m512 x, size_t lanes) {
  __m256 v = _mm512_castps512_ps256(x);
  if (lanes >= 8) {
    _mm256_storeu_ps(out, v);
    out += 8;
    lanes -= 8;
    v = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(x), 1));
  }
  __m128 q = _mm256_castps256_ps128(v);
  if (lanes >= 4) {
    _mm_storeu_ps(out, q);
    out += 4;
    lanes -= 4;
    q = _mm256_extractf128_ps(v, 1);
  }
  if (lanes >= 2) {
    _mm_storel_pi(reinterpret_cast<__m64*>(out), q);
    out += 2;
    lanes -= 2;
    q = _mm_movehl_ps(q, q);
  }
  if (lanes >= 1) _mm_store_ss(out, q);
}

// x to out: 16 floats, or the first `lanes`.
__attribute__((always_inline)) inline void Store(float* out, __m512 x, size_t lanes) {
  if (lanes >= 16) {
    _mm512_storeu_ps(out, x);
  } else {
    StoreFirst(out, x, lanes);
  }
}

inline size_t Min(size_t a, size_t b) { return a < b ? a : b; }

}  // namespace p2cws::nn::avx512
