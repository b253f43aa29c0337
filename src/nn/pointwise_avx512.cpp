// The AVX-512F 1x1 kernels (nn/pointwise.h): 8x32 tiles (16 independent accumulators, K
// unrolled by the compiler), a 16x16 tile for a last block of at most 16 channels. Compiled
// with -mavx512f; called only when CpuHas(Isa::kAvx512) (nn/pointwise.cpp).
#include <immintrin.h>

#include "nn/kernels.h"
#include "nn/simd_avx512.h"

namespace p2cws::nn::internal {

namespace {

using avx512::Lanes;
using avx512::Store;

constexpr size_t kBlock = kPointwiseBlock;  // output channels per packed block: two vectors

// One MR x (16 * NV) output tile: acc = bias; acc += a[i][k] * w[k] for k in order; then
// (+ residual), clamp, store. `w` is one packed block [k][32]. kMasked: only the first n0 / n1
// lanes of the two vectors are real channels (stores are never masked: nn/simd_avx512.h).
template <int MR, int NV, bool kMasked>
__attribute__((always_inline)) inline void Tile(const float* a, size_t k, const float* w,
                                                const float* bias, float* c, size_t ldc,
                                                const float* r, size_t n0, size_t n1, float lo,
                                                float hi) {
  __m512 acc[MR][NV];
  _Pragma("GCC unroll 16") for (int i = 0; i < MR; ++i) {
    acc[i][0] = _mm512_loadu_ps(bias);
    if constexpr (NV == 2) acc[i][1] = _mm512_loadu_ps(bias + 16);
  }
  for (size_t kk = 0; kk < k; ++kk) {
    const __m512 w0 = _mm512_load_ps(w + kk * kBlock);
    [[maybe_unused]] __m512 w1;
    if constexpr (NV == 2) w1 = _mm512_load_ps(w + kk * kBlock + 16);
    _Pragma("GCC unroll 16") for (int i = 0; i < MR; ++i) {
      const __m512 av = _mm512_set1_ps(a[i * k + kk]);
      acc[i][0] = _mm512_fmadd_ps(av, w0, acc[i][0]);
      if constexpr (NV == 2) acc[i][1] = _mm512_fmadd_ps(av, w1, acc[i][1]);
    }
  }
  const __m512 vlo = _mm512_set1_ps(lo), vhi = _mm512_set1_ps(hi);
  _Pragma("GCC unroll 16") for (int i = 0; i < MR; ++i) {
    _Pragma("GCC unroll 2") for (int j = 0; j < NV; ++j) {
      float* out = c + i * ldc + 16 * j;
      __m512 x = acc[i][j];
      if constexpr (kMasked) {
        const size_t lanes = j == 0 ? n0 : n1;
        if (r) x = _mm512_add_ps(x, _mm512_maskz_loadu_ps(Lanes(lanes), r + i * ldc + 16 * j));
        Store(out, _mm512_min_ps(_mm512_max_ps(x, vlo), vhi), lanes);
      } else {
        if (r) x = _mm512_add_ps(x, _mm512_loadu_ps(r + i * ldc + 16 * j));
        _mm512_storeu_ps(out, _mm512_min_ps(_mm512_max_ps(x, vlo), vhi));
      }
    }
  }
}

struct Plan {
  const PointwiseJob* j;
  size_t wide;  // blocks run as MR x 32 tiles
  bool narrow;  // one more block of <= 16 channels, run as 16-wide tiles
};

// MR rows (pixels): the wide blocks as MR x 32 tiles (kNarrow false) or the narrow last block as
// an MR x 16 tile (kNarrow true).
template <int MR, bool kNarrow>
void Rows(const Plan& p, const float* a, const float* r, float* c) {
  const PointwiseJob& j = *p.j;
  if constexpr (kNarrow) {
    const size_t n0 = p.wide * kBlock, left = j.n - n0;
    const float* w = j.packed + p.wide * j.k * kBlock;
    const float* rr = r ? r + n0 : nullptr;
    if (left == 16) {
      Tile<MR, 1, false>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 0, 0, j.lo, j.hi);
    } else {
      Tile<MR, 1, true>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, left, 0, j.lo, j.hi);
    }
  } else {
    for (size_t b = 0; b < p.wide; ++b) {
      const size_t n0 = b * kBlock, left = j.n - n0;
      const float* w = j.packed + b * j.k * kBlock;
      const float* rr = r ? r + n0 : nullptr;
      if (left >= kBlock) {
        Tile<MR, 2, false>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 0, 0, j.lo, j.hi);
      } else {
        Tile<MR, 2, true>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 16, left - 16, j.lo, j.hi);
      }
    }
  }
}

// `rows` (< MR + 1) rows: the tile height that fits exactly.
template <int MR, bool kNarrow>
void TailRows(int rows, const Plan& p, const float* a, const float* r, float* c) {
  if constexpr (MR > 0) {
    if (rows == MR) {
      Rows<MR, kNarrow>(p, a, r, c);
    } else {
      TailRows<MR - 1, kNarrow>(rows, p, a, r, c);
    }
  }
}

}  // namespace

void PointwiseAvx512(const PointwiseJob& j, const float* x, const float* residual, float* y,
                     size_t begin, size_t end) {
  if (end <= begin) return;
  // A last block of at most 16 channels runs as 16x16 tiles: the same 16 accumulators.
  const bool narrow = j.n - (j.blocks - 1) * kBlock <= 16;
  const Plan p{&j, narrow ? j.blocks - 1 : j.blocks, narrow};
  const size_t k = j.k, n = j.n;
  auto a = [&](size_t row) { return x + row * k; };
  auto r = [&](size_t row) { return residual ? residual + row * n : nullptr; };
  auto c = [&](size_t row) { return y + row * n; };
  // 16 rows at a time, every block of them before the next rows: each output row is written
  // once and each input row read from cache.
  size_t i = begin;
  for (; i + 16 <= end; i += 16) {
    if (p.wide > 0) {
      Rows<8, false>(p, a(i), r(i), c(i));
      Rows<8, false>(p, a(i + 8), r(i + 8), c(i + 8));
    }
    if (narrow) Rows<16, true>(p, a(i), r(i), c(i));
  }
  if (i == end) return;
  if (p.wide > 0) {
    size_t t = i;
    if (t + 8 <= end) {
      Rows<8, false>(p, a(t), r(t), c(t));
      t += 8;
    }
    if (t < end) TailRows<7, false>(static_cast<int>(end - t), p, a(t), r(t), c(t));
  }
  if (narrow) TailRows<15, true>(static_cast<int>(end - i), p, a(i), r(i), c(i));
}

}  // namespace p2cws::nn::internal
