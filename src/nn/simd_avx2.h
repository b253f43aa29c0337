// Internal to the AVX2 + FMA kernel files (compiled with -mavx2 -mfma only): masks for the
// first lanes of 8, and writing the first lanes of a vector with plain stores (pieces of 4, 2
// and 1 floats, as the AVX-512 kernels do: nn/simd_avx512.h).
#pragma once

#include <immintrin.h>

#include <cstddef>

namespace p2cws::nn::avx2 {

// The first `lanes` of 8 set (all when lanes >= 8): for _mm256_maskload_ps.
inline __m256i Lanes(size_t lanes) {
  const int n = lanes >= 8 ? 8 : static_cast<int>(lanes);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

// x to out: 8 floats, or the first `lanes`.
__attribute__((always_inline)) inline void Store(float* out, __m256 x, size_t lanes) {
  if (lanes >= 8) {
    _mm256_storeu_ps(out, x);
    return;
  }
  __m128 q = _mm256_castps256_ps128(x);
  if (lanes >= 4) {
    _mm_storeu_ps(out, q);
    out += 4;
    lanes -= 4;
    q = _mm256_extractf128_ps(x, 1);
  }
  if (lanes >= 2) {
    _mm_storel_pi(reinterpret_cast<__m64*>(out), q);
    out += 2;
    lanes -= 2;
    q = _mm_movehl_ps(q, q);
  }
  if (lanes >= 1) _mm_store_ss(out, q);
}

inline size_t Min(size_t a, size_t b) { return a < b ? a : b; }

}  // namespace p2cws::nn::avx2
