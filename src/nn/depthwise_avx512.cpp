// The AVX-512F depthwise kernels (nn/depthwise.h): a channel block's 9 or 25 filter vectors in
// registers, 8 (3x3) or 4 (5x5) output pixels side by side. Compiled with -mavx512f; called only
// when CpuHas(Isa::kAvx512) (nn/depthwise.cpp).
#include <immintrin.h>

#include "nn/kernels.h"
#include "nn/simd_avx512.h"

namespace p2cws::nn::internal {

namespace {

using avx512::Lanes;
using avx512::Min;
using avx512::Store;

constexpr size_t kLanes = kDepthwiseLanes;  // channels per block
constexpr size_t kBand = kDepthwiseBand;    // output rows per strip

// P output pixels side by side, from output column `ox`, one channel block, reading a
// zero-padded strip (16 floats per pixel, `pw` pixels per row; `rows` points at the strip row of
// kernel row 0). Taps in XNNPACK's order: tap t = kx * K + ky.
template <int K, int S, int P>
__attribute__((always_inline)) inline void Group(const __m512* w, __m512 bias, const float* rows,
                                                 size_t pw, size_t ox, float* out, size_t c,
                                                 size_t lanes, __m512 vlo, __m512 vhi) {
  __m512 acc[P];
  _Pragma("GCC unroll 8") for (int p = 0; p < P; ++p) acc[p] = bias;
  _Pragma("GCC unroll 5") for (int kx = 0; kx < K; ++kx) {
    _Pragma("GCC unroll 5") for (int ky = 0; ky < K; ++ky) {
      const __m512 wt = w[kx * K + ky];
      const float* row = rows + ky * pw * kLanes;
      _Pragma("GCC unroll 8") for (int p = 0; p < P; ++p) {
        const size_t ix = (ox + p) * S + kx;
        acc[p] = _mm512_fmadd_ps(_mm512_load_ps(row + ix * kLanes), wt, acc[p]);
      }
    }
  }
  _Pragma("GCC unroll 8") for (int p = 0; p < P; ++p) {
    Store(out + (ox + p) * c, _mm512_min_ps(_mm512_max_ps(acc[p], vlo), vhi), lanes);
  }
}

// Output rows [r0, r1) of one channel block: strips of kBand rows copied with their zero
// padding (and a cut channel block's zero lanes), then every tap a plain aligned load.
template <int K, int S>
void Block(const DepthwiseJob& j, const float* x, float* y, size_t block, size_t r0, size_t r1,
           float* strip) {
  const DepthwiseShape& s = j.s;
  constexpr size_t P = K == 3 ? 8 : 4;
  __m512 w[K * K];
  const float* wb = j.packed + block * K * K * kLanes;
  for (int t = 0; t < K * K; ++t) w[t] = _mm512_load_ps(wb + t * kLanes);
  const __m512 bias = _mm512_load_ps(j.bias + block * kLanes);
  const __m512 vlo = _mm512_set1_ps(j.lo), vhi = _mm512_set1_ps(j.hi);
  const size_t c = s.channels, c0 = block * kLanes;
  const size_t lanes = Min(kLanes, c - c0);
  const __mmask16 cmask = Lanes(lanes);
  const size_t pw = (s.out_w - 1) * S + K;  // padded strip width
  const __m512 zero = _mm512_setzero_ps();
  size_t r = r0;
  while (r < r1) {
    // A band stays inside one image.
    const size_t image = r / s.out_h, oy0 = r % s.out_h;
    const size_t band = Min(Min(kBand, r1 - r), s.out_h - oy0);
    const float* xi = x + image * s.in_h * s.in_w * c + c0;
    const size_t strip_rows = (band - 1) * S + K;
    for (size_t sr = 0; sr < strip_rows; ++sr) {
      const long iy = static_cast<long>(oy0 * S + sr) - static_cast<long>(s.pad_top);
      float* dst = strip + sr * pw * kLanes;
      if (iy < 0 || iy >= static_cast<long>(s.in_h)) {
        for (size_t i = 0; i < pw; ++i) _mm512_store_ps(dst + i * kLanes, zero);
        continue;
      }
      const float* src = xi + static_cast<size_t>(iy) * s.in_w * c;
      for (size_t i = 0; i < pw; ++i) {
        const long ix = static_cast<long>(i) - static_cast<long>(s.pad_left);
        const bool inside = ix >= 0 && ix < static_cast<long>(s.in_w);
        _mm512_store_ps(
            dst + i * kLanes,
            inside ? _mm512_maskz_loadu_ps(cmask, src + static_cast<size_t>(ix) * c) : zero);
      }
    }
    for (size_t b = 0; b < band; ++b) {
      const float* rows = strip + b * S * pw * kLanes;
      float* yr = y + (r + b) * s.out_w * c + c0;
      size_t ox = 0;
      for (; ox + P <= s.out_w; ox += P)
        Group<K, S, P>(w, bias, rows, pw, ox, yr, c, lanes, vlo, vhi);
      if (ox + 4 <= s.out_w && P > 4) {
        Group<K, S, 4>(w, bias, rows, pw, ox, yr, c, lanes, vlo, vhi);
        ox += 4;
      }
      if (ox + 2 <= s.out_w) {
        Group<K, S, 2>(w, bias, rows, pw, ox, yr, c, lanes, vlo, vhi);
        ox += 2;
      }
      if (ox < s.out_w) Group<K, S, 1>(w, bias, rows, pw, ox, yr, c, lanes, vlo, vhi);
    }
    r += band;
  }
}

}  // namespace

void DepthwiseAvx512(const DepthwiseJob& j, const float* x, float* y, size_t begin, size_t end,
                     float* strip) {
  using Fn = void (*)(const DepthwiseJob&, const float*, float*, size_t, size_t, size_t, float*);
  const Fn fn = j.s.kernel == 3 ? (j.s.stride == 1 ? &Block<3, 1> : &Block<3, 2>)
                                : (j.s.stride == 1 ? &Block<5, 1> : &Block<5, 2>);
  // Bands of rows outer, blocks inner: the input rows a band reads stay in cache across blocks.
  for (size_t r = begin; r < end; r += kBand) {
    const size_t e = Min(end, r + kBand);
    for (size_t b = 0; b < j.blocks; ++b) fn(j, x, y, b, r, e, strip);
  }
}

}  // namespace p2cws::nn::internal
