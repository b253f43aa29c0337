// Internal: the plain-data interface between the portable weight classes (nn/pointwise.cpp,
// nn/depthwise.cpp: packing, checks, dispatch) and the per-ISA kernel files
// (nn/*_avx512.cpp, nn/*_avx2.cpp). Those files are compiled with their ISA's flags
// (nn/CMakeLists.txt, as ncnn does) and include nothing but this header and <immintrin.h>:
// an inline function of a shared header compiled there could otherwise be the copy the linker
// keeps for the whole program, and run AVX-512 code on a CPU without it.
#pragma once

#include <cstddef>

namespace p2cws::nn {

struct DepthwiseShape {
  size_t kernel = 3;                 // kernel_h == kernel_w: 3 or 5
  size_t stride = 1;                 // stride_h == stride_w: 1 or 2
  size_t pad_top = 0, pad_left = 0;  // bottom and right follow from the output size
  size_t channels = 0;
  size_t in_h = 0, in_w = 0, out_h = 0, out_w = 0;
};

namespace internal {

// Packed 1x1 weights: per block of 32 output channels [k][32], zero-padded; bias [blocks * 32].
constexpr size_t kPointwiseBlock = 32;
struct PointwiseJob {
  const float* packed;
  const float* bias;
  size_t k, n, blocks;
  float lo, hi;
};
// Pixels [begin, end) of x [pixels, k] -> y [pixels, n], + residual (or null) before the clamp.
void PointwiseAvx512(const PointwiseJob& j, const float* x, const float* residual, float* y,
                     size_t begin, size_t end);
void PointwiseAvx2(const PointwiseJob& j, const float* x, const float* residual, float* y,
                   size_t begin, size_t end);

// Packed depthwise weights: per block of 16 channels [taps][16] (tap t = kx * K + ky), zero-padded;
// bias [blocks * 16]. The strip: kDepthwiseBand output rows of padded input, 16 floats a pixel.
constexpr size_t kDepthwiseLanes = 16;
constexpr size_t kDepthwiseBand = 8;
struct DepthwiseJob {
  DepthwiseShape s;
  const float* packed;
  const float* bias;
  size_t blocks;
  float lo, hi;
};
// Output rows [begin, end) of y [images, out_h, out_w, C] from x [images, in_h, in_w, C].
void DepthwiseAvx512(const DepthwiseJob& j, const float* x, float* y, size_t begin, size_t end,
                     float* strip);
void DepthwiseAvx2(const DepthwiseJob& j, const float* x, float* y, size_t begin, size_t end,
                   float* strip);

}  // namespace internal
}  // namespace p2cws::nn
