// nn::DepthwiseWeights — a depthwise convolution (one filter per channel, 3x3 or 5x5, stride 1
// or 2, any zero padding) over NHWC images, by P2CWS's own kernels (AVX-512F or AVX2 + FMA:
// nn/isa.h).
//
// Why: after our 1x1 kernels (nn/pointwise.h), XNNPACK's depthwise kernels were the largest
// remaining cost of BlazePose (a third of full's time). The snapshot's kernels gather every
// tap through an indirection buffer, one output pixel at a time, so each pixel's 25 taps are
// one dependent FMA chain. These kernels keep a channel block's 9 or 25 filter vectors in
// registers (AVX2: 3x3's 9, 5x5's from L1) and run 4 or 8 output pixels side by side:
// independent chains, one load per FMA.
//
// Arithmetic: y = clamp(bias + sum over taps of x * w, out_min, out_max), one FMA per tap from
// the bias, taps in XNNPACK's order (kernel column by column, each column top to bottom), a tap
// in the padding adding x = 0 as XNNPACK's zero buffer does: the results equal XNNPACK's bit for
// bit, whichever set runs (tests/nn/test_depthwise.cpp).
//
// Availability: Supports() says which shapes these kernels take; the weights are built for one
// kernel set the CPU has (the constructor throws otherwise, as nn/pointwise.h's). The XNNPACK
// backend leaves other depthwise convolutions to XNNPACK.
#pragma once

#include <cstddef>
#include <memory>

#include "nn/isa.h"
#include "nn/kernels.h"
#include "nn/nhwc_graph.h"

namespace p2cws::nn {

// The kernel, stride, pads and sizes of a kDepthwiseConv node of g.
DepthwiseShape DepthwiseShapeOf(const NhwcGraph& g, const NhwcNode& n);
// A depthwise node these kernels can run (depth multiplier 1, dilation 1, Supports()), and one
// they should (Preferred()).
bool DepthwiseKernelsTake(const NhwcGraph& g, const NhwcNode& n);
bool DepthwiseKernelsPrefer(const NhwcGraph& g, const NhwcNode& n);

class DepthwiseWeights {
 public:
  // Kernels exist for this shape (dilation 1 and depth multiplier 1 assumed by the caller).
  static bool Supports(size_t kernel_h, size_t kernel_w, size_t stride_h, size_t stride_w);
  // Worth using over XNNPACK's (measured per layer of BlazePose and CenterNet,
  // docs/PERFORMANCE.md): every 5x5 (2-3x faster), 3x3 stride 1 on maps at least 8 wide; not 3x3
  // stride 2 (copying the strip costs more than its 2.25 FMAs per input pixel) nor tiny maps.
  static bool Preferred(const DepthwiseShape& shape);
  // filter: [kernel, kernel, channels] (XNNPACK's [1, kh, kw, C] layout); bias: [C] or null.
  // isa: avx512 or avx2, one the CPU has (throws core::Error otherwise).
  DepthwiseWeights(const float* filter, const float* bias, const DepthwiseShape& shape, Isa isa);
  const DepthwiseShape& Shape() const { return s_; }
  Isa KernelIsa() const { return isa_; }

  // Output rows [begin, end) of y [images, out_h, out_w, C] (row r is image r / out_h, row
  // r % out_h) from x [images, in_h, in_w, C]. x and y must not overlap. `strip`: scratch of
  // StripFloats() floats, 64-byte aligned, one per thread running at the same time.
  void Run(const float* x, float* y, size_t begin, size_t end, float out_min, float out_max,
           float* strip) const;
  size_t StripFloats() const;

 private:
  struct Free {
    void operator()(float* p) const;
  };
  DepthwiseShape s_;
  Isa isa_ = Isa::kBaseline;
  size_t blocks_ = 0;
  std::unique_ptr<float, Free> packed_;  // per block of 16 channels: [taps][16], zero-padded
  std::unique_ptr<float, Free> bias_;    // [blocks * 16], zero-padded
};

}  // namespace p2cws::nn
