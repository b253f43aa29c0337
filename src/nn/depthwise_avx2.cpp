// The AVX2 + FMA depthwise kernels (nn/depthwise.h) for x86-64-v3 CPUs: the same strips of 16
// channels as the AVX-512 kernels, each half of 8 channels run on its own: 4 output pixels side
// by side, 3x3's 9 filter vectors in registers (9 + 4 accumulators of the 16), 5x5's read from
// L1 once per tap for the 4 pixels. Compiled with -mavx2 -mfma; called only when
// CpuHas(Isa::kAvx2) (nn/depthwise.cpp).
#include <immintrin.h>

#include "nn/kernels.h"
#include "nn/simd_avx2.h"

namespace p2cws::nn::internal {

namespace {

using avx2::Lanes;
using avx2::Min;
using avx2::Store;

constexpr size_t kLanes = kDepthwiseLanes;  // channels per block (and floats per strip pixel)
constexpr size_t kBand = kDepthwiseBand;

// P output pixels side by side of one half block (`rows` already offset to the half), taps in
// XNNPACK's order: tap t = kx * K + ky, weights `w` (tap t at w + t * kLanes).
template <int K, int S, int P>
__attribute__((always_inline)) inline void Group(const float* w, __m256 bias, const float* rows,
                                                 size_t pw, size_t ox, float* out, size_t c,
                                                 size_t lanes, __m256 vlo, __m256 vhi) {
  __m256 acc[P];
  _Pragma("GCC unroll 4") for (int p = 0; p < P; ++p) acc[p] = bias;
  _Pragma("GCC unroll 5") for (int kx = 0; kx < K; ++kx) {
    _Pragma("GCC unroll 5") for (int ky = 0; ky < K; ++ky) {
      const __m256 wt = _mm256_load_ps(w + (kx * K + ky) * kLanes);
      const float* row = rows + ky * pw * kLanes;
      _Pragma("GCC unroll 4") for (int p = 0; p < P; ++p) {
        const size_t ix = (ox + p) * S + kx;
        acc[p] = _mm256_fmadd_ps(_mm256_load_ps(row + ix * kLanes), wt, acc[p]);
      }
    }
  }
  _Pragma("GCC unroll 4") for (int p = 0; p < P; ++p) {
    Store(out + (ox + p) * c, _mm256_min_ps(_mm256_max_ps(acc[p], vlo), vhi), lanes);
  }
}

template <int K, int S>
void Block(const DepthwiseJob& j, const float* x, float* y, size_t block, size_t r0, size_t r1,
           float* strip) {
  const DepthwiseShape& s = j.s;
  constexpr size_t P = 4;
  const float* wb = j.packed + block * K * K * kLanes;
  const __m256 vlo = _mm256_set1_ps(j.lo), vhi = _mm256_set1_ps(j.hi);
  const size_t c = s.channels, c0 = block * kLanes;
  const size_t lanes = Min(kLanes, c - c0);
  const size_t lanes0 = Min(lanes, 8), lanes1 = lanes - lanes0;
  const __m256i mask0 = Lanes(lanes0), mask1 = Lanes(lanes1);
  const size_t pw = (s.out_w - 1) * S + K;  // padded strip width
  const __m256 zero = _mm256_setzero_ps();
  size_t r = r0;
  while (r < r1) {
    const size_t image = r / s.out_h, oy0 = r % s.out_h;
    const size_t band = Min(Min(kBand, r1 - r), s.out_h - oy0);
    const float* xi = x + image * s.in_h * s.in_w * c + c0;
    const size_t strip_rows = (band - 1) * S + K;
    for (size_t sr = 0; sr < strip_rows; ++sr) {
      const long iy = static_cast<long>(oy0 * S + sr) - static_cast<long>(s.pad_top);
      float* dst = strip + sr * pw * kLanes;
      if (iy < 0 || iy >= static_cast<long>(s.in_h)) {
        for (size_t i = 0; i < pw; ++i) {
          _mm256_store_ps(dst + i * kLanes, zero);
          _mm256_store_ps(dst + i * kLanes + 8, zero);
        }
        continue;
      }
      const float* src = xi + static_cast<size_t>(iy) * s.in_w * c;
      for (size_t i = 0; i < pw; ++i) {
        const long ix = static_cast<long>(i) - static_cast<long>(s.pad_left);
        const bool inside = ix >= 0 && ix < static_cast<long>(s.in_w);
        __m256 v0 = zero, v1 = zero;
        if (inside) {
          const float* p = src + static_cast<size_t>(ix) * c;
          v0 = _mm256_maskload_ps(p, mask0);
          if (lanes1 > 0) v1 = _mm256_maskload_ps(p + 8, mask1);
        }
        _mm256_store_ps(dst + i * kLanes, v0);
        _mm256_store_ps(dst + i * kLanes + 8, v1);
      }
    }
    for (size_t half = 0; half < 2; ++half) {
      const size_t hl = half == 0 ? lanes0 : lanes1;
      if (hl == 0) break;
      const float* w = wb + half * 8;
      const __m256 bias = _mm256_load_ps(j.bias + block * kLanes + half * 8);
      for (size_t b = 0; b < band; ++b) {
        const float* rows = strip + b * S * pw * kLanes + half * 8;
        float* yr = y + (r + b) * s.out_w * c + c0 + half * 8;
        size_t ox = 0;
        for (; ox + P <= s.out_w; ox += P)
          Group<K, S, P>(w, bias, rows, pw, ox, yr, c, hl, vlo, vhi);
        if (ox + 2 <= s.out_w) {
          Group<K, S, 2>(w, bias, rows, pw, ox, yr, c, hl, vlo, vhi);
          ox += 2;
        }
        if (ox < s.out_w) Group<K, S, 1>(w, bias, rows, pw, ox, yr, c, hl, vlo, vhi);
      }
    }
    r += band;
  }
}

}  // namespace

void DepthwiseAvx2(const DepthwiseJob& j, const float* x, float* y, size_t begin, size_t end,
                   float* strip) {
  using Fn = void (*)(const DepthwiseJob&, const float*, float*, size_t, size_t, size_t, float*);
  const Fn fn = j.s.kernel == 3 ? (j.s.stride == 1 ? &Block<3, 1> : &Block<3, 2>)
                                : (j.s.stride == 1 ? &Block<5, 1> : &Block<5, 2>);
  for (size_t r = begin; r < end; r += kBand) {
    const size_t e = Min(end, r + kBand);
    for (size_t b = 0; b < j.blocks; ++b) fn(j, x, y, b, r, e, strip);
  }
}

}  // namespace p2cws::nn::internal
