// The AVX2 + FMA 1x1 kernels (nn/pointwise.h) for x86-64-v3 CPUs: 6x16 tiles (12 independent
// accumulators of 8 floats, two weight vectors and one broadcast: 15 of the 16 registers), over
// the same packed blocks of 32 channels as the AVX-512 kernels, one 16-channel half at a time.
// Compiled with -mavx2 -mfma; called only when CpuHas(Isa::kAvx2) (nn/pointwise.cpp).
#include <immintrin.h>

#include "nn/kernels.h"
#include "nn/simd_avx2.h"

namespace p2cws::nn::internal {

namespace {

using avx2::Lanes;
using avx2::Store;

constexpr size_t kBlock = kPointwiseBlock;
constexpr int kRows = 6;  // tile height

// One MR x (8 * NV) tile at `w` (a packed block's half: rows kBlock floats apart): acc = bias;
// acc += a[i][k] * w[k] for k in order; then (+ residual), clamp, store. kMasked: only the
// first n0 / n1 lanes of the two vectors are real channels.
template <int MR, int NV, bool kMasked>
__attribute__((always_inline)) inline void Tile(const float* a, size_t k, const float* w,
                                                const float* bias, float* c, size_t ldc,
                                                const float* r, size_t n0, size_t n1, float lo,
                                                float hi) {
  __m256 acc[MR][NV];
  _Pragma("GCC unroll 8") for (int i = 0; i < MR; ++i) {
    acc[i][0] = _mm256_loadu_ps(bias);
    if constexpr (NV == 2) acc[i][1] = _mm256_loadu_ps(bias + 8);
  }
  for (size_t kk = 0; kk < k; ++kk) {
    const __m256 w0 = _mm256_load_ps(w + kk * kBlock);
    [[maybe_unused]] __m256 w1;
    if constexpr (NV == 2) w1 = _mm256_load_ps(w + kk * kBlock + 8);
    _Pragma("GCC unroll 8") for (int i = 0; i < MR; ++i) {
      const __m256 av = _mm256_broadcast_ss(a + i * k + kk);
      acc[i][0] = _mm256_fmadd_ps(av, w0, acc[i][0]);
      if constexpr (NV == 2) acc[i][1] = _mm256_fmadd_ps(av, w1, acc[i][1]);
    }
  }
  const __m256 vlo = _mm256_set1_ps(lo), vhi = _mm256_set1_ps(hi);
  _Pragma("GCC unroll 8") for (int i = 0; i < MR; ++i) {
    _Pragma("GCC unroll 2") for (int j = 0; j < NV; ++j) {
      float* out = c + i * ldc + 8 * j;
      __m256 x = acc[i][j];
      if constexpr (kMasked) {
        const size_t lanes = j == 0 ? n0 : n1;
        if (lanes == 0) continue;
        if (r) x = _mm256_add_ps(x, _mm256_maskload_ps(r + i * ldc + 8 * j, Lanes(lanes)));
        Store(out, _mm256_min_ps(_mm256_max_ps(x, vlo), vhi), lanes);
      } else {
        if (r) x = _mm256_add_ps(x, _mm256_loadu_ps(r + i * ldc + 8 * j));
        _mm256_storeu_ps(out, _mm256_min_ps(_mm256_max_ps(x, vlo), vhi));
      }
    }
  }
}

// MR rows: every 16-channel column group of every block.
template <int MR>
void Rows(const PointwiseJob& j, const float* a, const float* r, float* c) {
  for (size_t g = 0; g * 16 < j.n; ++g) {
    const size_t n0 = g * 16, left = j.n - n0;
    const float* w = j.packed + (g / 2) * j.k * kBlock + (g % 2) * 16;
    const float* rr = r ? r + n0 : nullptr;
    if (left >= 16) {
      Tile<MR, 2, false>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 0, 0, j.lo, j.hi);
    } else if (left > 8) {
      Tile<MR, 2, true>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 8, left - 8, j.lo, j.hi);
    } else if (left == 8) {
      Tile<MR, 1, false>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 0, 0, j.lo, j.hi);
    } else {
      Tile<MR, 1, true>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, left, 0, j.lo, j.hi);
    }
  }
}

template <int MR>
void TailRows(int rows, const PointwiseJob& j, const float* a, const float* r, float* c) {
  if constexpr (MR > 0) {
    if (rows == MR) {
      Rows<MR>(j, a, r, c);
    } else {
      TailRows<MR - 1>(rows, j, a, r, c);
    }
  }
}

}  // namespace

void PointwiseAvx2(const PointwiseJob& j, const float* x, const float* residual, float* y,
                   size_t begin, size_t end) {
  size_t i = begin;
  for (; i + kRows <= end; i += kRows) {
    Rows<kRows>(j, x + i * j.k, residual ? residual + i * j.n : nullptr, y + i * j.n);
  }
  if (i < end) {
    TailRows<kRows - 1>(static_cast<int>(end - i), j, x + i * j.k,
                        residual ? residual + i * j.n : nullptr, y + i * j.n);
  }
}

}  // namespace p2cws::nn::internal
