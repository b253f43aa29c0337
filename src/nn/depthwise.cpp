#include "nn/depthwise.h"

#include <immintrin.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "core/error.h"
#include "nn/kernel_util.h"

namespace p2cws::nn {

namespace {

using internal::AlignedZeroFloats;
using internal::Lanes;
using internal::Store;

constexpr size_t kLanes = 16;  // channels per block

// P output pixels side by side, from output column `ox`, one channel block, reading a
// zero-padded strip (16 floats per pixel, `pw` pixels per row; `rows` points at the strip row of
// kernel row 0). Taps in XNNPACK's order: tap t = kx * K + ky.
template <int K, int S, int P>
__attribute__((target("avx512f"), always_inline)) inline void Group(const __m512* w, __m512 bias,
                                                                    const float* rows, size_t pw,
                                                                    size_t ox, float* out, size_t c,
                                                                    size_t lanes, __m512 vlo,
                                                                    __m512 vhi) {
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

// Output rows per strip: the strip holds (kBand - 1) * S + K padded input rows.
constexpr size_t kBand = 8;

// Output rows [r0, r1) of one channel block: strips of kBand rows copied with their zero
// padding (and a cut channel block's zero lanes), then every tap a plain aligned load.
template <int K, int S>
__attribute__((target("avx512f"))) void Block(const DepthwiseShape& s, const float* packed,
                                              const float* bias_p, const float* x, float* y,
                                              size_t block, size_t r0, size_t r1, float lo,
                                              float hi, float* strip) {
  constexpr size_t P = K == 3 ? 8 : 4;
  __m512 w[K * K];
  const float* wb = packed + block * K * K * kLanes;
  for (int t = 0; t < K * K; ++t) w[t] = _mm512_load_ps(wb + t * kLanes);
  const __m512 bias = _mm512_load_ps(bias_p + block * kLanes);
  const __m512 vlo = _mm512_set1_ps(lo), vhi = _mm512_set1_ps(hi);
  const size_t c = s.channels, c0 = block * kLanes;
  const size_t lanes = std::min(kLanes, c - c0);
  const __mmask16 cmask = Lanes(lanes);
  const size_t pw = (s.out_w - 1) * S + K;  // padded strip width
  const __m512 zero = _mm512_setzero_ps();
  size_t r = r0;
  while (r < r1) {
    // A band stays inside one image.
    const size_t image = r / s.out_h, oy0 = r % s.out_h;
    const size_t band = std::min({kBand, r1 - r, s.out_h - oy0});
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

DepthwiseShape DepthwiseShapeOf(const NhwcGraph& g, const NhwcNode& n) {
  const auto& in = g.values.at(n.inputs.at(0)).shape;
  const auto& out = g.values.at(n.output).shape;
  DepthwiseShape d;
  d.kernel = n.kernel_h;
  d.stride = n.stride_h;
  d.pad_top = n.pad_top;
  d.pad_left = n.pad_left;
  d.channels = n.channels;
  d.in_h = in.at(1);
  d.in_w = in.at(2);
  d.out_h = out.at(1);
  d.out_w = out.at(2);
  return d;
}

bool DepthwiseKernelsTake(const NhwcGraph& g, const NhwcNode& n) {
  return n.kind == OpKind::kDepthwiseConv && n.depth_multiplier == 1 && n.dilation_h == 1 &&
         n.dilation_w == 1 && g.values.at(n.inputs.at(0)).shape.size() == 4 &&
         DepthwiseWeights::Supports(n.kernel_h, n.kernel_w, n.stride_h, n.stride_w);
}

bool DepthwiseKernelsPrefer(const NhwcGraph& g, const NhwcNode& n) {
  return DepthwiseKernelsTake(g, n) && DepthwiseWeights::Preferred(DepthwiseShapeOf(g, n));
}

bool DepthwiseWeights::Supports(size_t kernel_h, size_t kernel_w, size_t stride_h,
                                size_t stride_w) {
  return kernel_h == kernel_w && (kernel_h == 3 || kernel_h == 5) && stride_h == stride_w &&
         (stride_h == 1 || stride_h == 2);
}

bool DepthwiseWeights::Preferred(const DepthwiseShape& shape) {
  if (!Supports(shape.kernel, shape.kernel, shape.stride, shape.stride)) return false;
  return shape.kernel == 5 || (shape.stride == 1 && shape.out_w >= 8);
}

void DepthwiseWeights::Free::operator()(float* p) const { std::free(p); }

DepthwiseWeights::DepthwiseWeights(const float* filter, const float* bias,
                                   const DepthwiseShape& shape)
    : s_(shape), blocks_((shape.channels + kLanes - 1) / kLanes) {
  if (!Supports(s_.kernel, s_.kernel, s_.stride, s_.stride) || s_.channels == 0)
    throw core::Error("nn: no depthwise kernel for this shape");
  const size_t k = s_.kernel, c = s_.channels, taps = k * k;
  packed_.reset(AlignedZeroFloats(blocks_ * taps * kLanes, "depthwise convolution weights"));
  bias_.reset(AlignedZeroFloats(blocks_ * kLanes, "depthwise convolution weights"));
  for (size_t ch = 0; ch < c; ++ch) {
    const size_t b = ch / kLanes, lane = ch % kLanes;
    for (size_t ky = 0; ky < k; ++ky) {
      for (size_t kx = 0; kx < k; ++kx) {
        packed_.get()[(b * taps + kx * k + ky) * kLanes + lane] = filter[(ky * k + kx) * c + ch];
      }
    }
    bias_.get()[ch] = bias ? bias[ch] : 0.f;
  }
}

size_t DepthwiseWeights::StripFloats() const {
  return ((kBand - 1) * s_.stride + s_.kernel) * ((s_.out_w - 1) * s_.stride + s_.kernel) * kLanes;
}

void DepthwiseWeights::Run(const float* x, float* y, size_t begin, size_t end, float out_min,
                           float out_max, float* strip) const {
  using Fn = void (*)(const DepthwiseShape&, const float*, const float*, const float*, float*,
                      size_t, size_t, size_t, float, float, float*);
  const Fn fn = s_.kernel == 3 ? (s_.stride == 1 ? &Block<3, 1> : &Block<3, 2>)
                               : (s_.stride == 1 ? &Block<5, 1> : &Block<5, 2>);
  // Bands of rows outer, blocks inner: the input rows a band reads stay in cache across blocks.
  for (size_t r = begin; r < end; r += kBand) {
    const size_t e = std::min(end, r + kBand);
    for (size_t b = 0; b < blocks_; ++b) {
      fn(s_, packed_.get(), bias_.get(), x, y, b, r, e, out_min, out_max, strip);
    }
  }
}

}  // namespace p2cws::nn
