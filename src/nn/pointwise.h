// nn::Pointwise — a 1x1 convolution (stride 1, no padding, one group) over NHWC pixels, run as a
// GEMM by P2CWS's own kernels (AVX-512F or AVX2 + FMA: nn/isa.h), with an optional residual Add
// fused into its output.
//
// Why: 1x1 convolutions are 96 % of BlazePose full's and 97 % of CenterNet's multiply-adds. The
// Debian XNNPACK snapshot (2022-02-16) runs them with a 7x16 AVX-512 kernel whose 7 accumulator
// chains cannot cover two FMA pipes of 4-cycle latency (docs/PERFORMANCE.md, perf profile).
// The AVX-512 kernels use 8x32 tiles (16 independent accumulators, K unrolled by the compiler),
// a 16x16 tile for a last block of at most 16 channels; the AVX2 ones 6x16 tiles (12
// accumulators); both write any channel count (nn/pointwise_avx512.cpp, nn/pointwise_avx2.cpp).
//
// Arithmetic: y = clamp(bias + sum_k x[k] * w[k] (+ residual), out_min, out_max), accumulated
// from the bias in k order with one FMA per term: the same order as XNNPACK's kernels, so the
// results equal XNNPACK's bit for bit, whichever set runs (tests/nn/test_pointwise.cpp). With
// the residual fused, the sum is rounded to float before the residual is added, exactly as a
// separate Add.
//
// Availability: the weights are built for one kernel set, which must be one this CPU has
// (CpuHas) and not baseline; the constructor throws otherwise, so Run never executes an
// instruction the CPU lacks. With baseline the XNNPACK backend leaves 1x1 convolutions to
// XNNPACK (nn/model.cpp).
// Threads: Run is re-entrant; the backend splits the pixel range over its pthreadpool.
#pragma once

#include <cstddef>
#include <memory>

#include "nn/isa.h"
#include "nn/nhwc_graph.h"

namespace p2cws::nn {

// A Conv node these kernels can run: 1x1, stride 1, dilation 1, no padding, one group.
bool PointwiseKernelsTake(const NhwcNode& n);

class PointwiseWeights {
 public:
  // filter: [out_channels, in_channels] (OHWI with 1x1 kernels); bias: [out_channels] or null.
  // isa: avx512 or avx2, one the CPU has (throws core::Error otherwise).
  PointwiseWeights(const float* filter, const float* bias, size_t out_channels, size_t in_channels,
                   Isa isa);
  size_t InChannels() const { return k_; }
  size_t OutChannels() const { return n_; }
  Isa KernelIsa() const { return isa_; }

  // Pixels [begin, end) of x [pixels, InChannels] -> y [pixels, OutChannels]; residual (same
  // shape as y, or null) is added before the clamp. x, y and residual must not overlap.
  void Run(const float* x, const float* residual, float* y, size_t begin, size_t end, float out_min,
           float out_max) const;

 private:
  struct Free {
    void operator()(float* p) const;
  };
  Isa isa_ = Isa::kBaseline;
  size_t k_ = 0, n_ = 0, blocks_ = 0;
  std::unique_ptr<float, Free> packed_;  // per block of 32 channels: [k][32], zero-padded
  std::unique_ptr<float, Free> bias_;    // [blocks * 32], zero-padded
};

}  // namespace p2cws::nn
