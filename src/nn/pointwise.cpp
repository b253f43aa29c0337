#include "nn/pointwise.h"

#include <immintrin.h>

#include <cstdlib>
#include <cstring>

#include "core/error.h"
#include "nn/kernel_util.h"

namespace p2cws::nn {

namespace {

using internal::AlignedZeroFloats;
using internal::Lanes;
using internal::Store;

constexpr size_t kBlock = 32;  // output channels per packed block: two 16-float vectors

// One MR x (16 * NV) output tile: acc = bias; acc += a[i][k] * w[k] for k in order; then
// (+ residual), clamp, store. `w` is one packed block [k][32]. kMasked: only the first n0 / n1
// lanes of the two vectors are real channels (stores are never masked: nn/kernel_util.h).
template <int MR, int NV, bool kMasked>
__attribute__((target("avx512f"), always_inline)) inline void Tile(
    const float* a, size_t k, const float* w, const float* bias, float* c, size_t ldc,
    const float* r, size_t n0, size_t n1, float lo, float hi) {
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

struct Job {
  const float* packed;
  const float* bias;
  size_t k, n;
  size_t wide;  // blocks run as MR x 32 tiles
  bool narrow;  // one more block of <= 16 channels, run as 16-wide tiles
  float lo, hi;
};

// MR rows (pixels): the wide blocks as MR x 32 tiles (kNarrow false) or the narrow last block as
// an MR x 16 tile (kNarrow true).
template <int MR, bool kNarrow>
__attribute__((target("avx512f"))) void Rows(const Job& j, const float* a, const float* r,
                                             float* c) {
  if constexpr (kNarrow) {
    const size_t n0 = j.wide * kBlock, left = j.n - n0;
    const float* w = j.packed + j.wide * j.k * kBlock;
    const float* rr = r ? r + n0 : nullptr;
    if (left == 16) {
      Tile<MR, 1, false>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, 0, 0, j.lo, j.hi);
    } else {
      Tile<MR, 1, true>(a, j.k, w, j.bias + n0, c + n0, j.n, rr, left, 0, j.lo, j.hi);
    }
  } else {
    for (size_t b = 0; b < j.wide; ++b) {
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
__attribute__((target("avx512f"))) void TailRows(int rows, const Job& j, const float* a,
                                                 const float* r, float* c) {
  if constexpr (MR > 0) {
    if (rows == MR) {
      Rows<MR, kNarrow>(j, a, r, c);
    } else {
      TailRows<MR - 1, kNarrow>(rows, j, a, r, c);
    }
  }
}

}  // namespace

bool PointwiseKernelsTake(const NhwcNode& n) {
  return n.kind == OpKind::kConv && n.kernel_h == 1 && n.kernel_w == 1 && n.stride_h == 1 &&
         n.stride_w == 1 && n.dilation_h == 1 && n.dilation_w == 1 && n.groups == 1 &&
         n.pad_top == 0 && n.pad_right == 0 && n.pad_bottom == 0 && n.pad_left == 0;
}

bool PointwiseSupported() {
  static const bool supported = __builtin_cpu_supports("avx512f");
  return supported;
}

void PointwiseWeights::Free::operator()(float* p) const { std::free(p); }

PointwiseWeights::PointwiseWeights(const float* filter, const float* bias, size_t out_channels,
                                   size_t in_channels)
    : k_(in_channels), n_(out_channels), blocks_((out_channels + kBlock - 1) / kBlock) {
  if (k_ == 0 || n_ == 0) throw core::Error("nn: a 1x1 convolution needs channels");
  packed_.reset(AlignedZeroFloats(blocks_ * k_ * kBlock, "1x1 convolution weights"));
  bias_.reset(AlignedZeroFloats(blocks_ * kBlock, "1x1 convolution weights"));
  float* w = packed_.get();
  for (size_t o = 0; o < n_; ++o) {
    const size_t b = o / kBlock, lane = o % kBlock;
    for (size_t i = 0; i < k_; ++i) w[(b * k_ + i) * kBlock + lane] = filter[o * k_ + i];
    bias_.get()[o] = bias ? bias[o] : 0.f;
  }
}

void PointwiseWeights::Run(const float* x, const float* residual, float* y, size_t begin,
                           size_t end, float out_min, float out_max) const {
  if (end <= begin) return;
  // A last block of at most 16 channels runs as 16x16 tiles: the same 16 accumulators.
  const bool narrow = n_ - (blocks_ - 1) * kBlock <= 16;
  const Job j{packed_.get(), bias_.get(), k_,     n_, narrow ? blocks_ - 1 : blocks_,
              narrow,        out_min,     out_max};
  auto at = [&](size_t row, const float** a, const float** r, float** c) {
    *a = x + row * k_;
    *r = residual ? residual + row * n_ : nullptr;
    *c = y + row * n_;
  };
  const float *a = nullptr, *r = nullptr;
  float* c = nullptr;
  // 16 rows at a time, every block of them before the next rows: each output row is written
  // once and each input row read from cache.
  size_t i = begin;
  for (; i + 16 <= end; i += 16) {
    if (j.wide > 0) {
      at(i, &a, &r, &c);
      Rows<8, false>(j, a, r, c);
      at(i + 8, &a, &r, &c);
      Rows<8, false>(j, a, r, c);
    }
    if (narrow) {
      at(i, &a, &r, &c);
      Rows<16, true>(j, a, r, c);
    }
  }
  if (i == end) return;
  if (j.wide > 0) {
    size_t t = i;
    if (t + 8 <= end) {
      at(t, &a, &r, &c);
      Rows<8, false>(j, a, r, c);
      t += 8;
    }
    if (t < end) {
      at(t, &a, &r, &c);
      TailRows<7, false>(static_cast<int>(end - t), j, a, r, c);
    }
  }
  if (narrow) {
    at(i, &a, &r, &c);
    TailRows<15, true>(static_cast<int>(end - i), j, a, r, c);
  }
}

}  // namespace p2cws::nn
