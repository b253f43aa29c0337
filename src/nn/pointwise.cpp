#include "nn/pointwise.h"

#include <cstdlib>
#include <string>

#include "core/error.h"
#include "nn/kernel_util.h"
#include "nn/kernels.h"

namespace p2cws::nn {

namespace {
constexpr size_t kBlock = internal::kPointwiseBlock;
}  // namespace

bool PointwiseKernelsTake(const NhwcNode& n) {
  return n.kind == OpKind::kConv && n.kernel_h == 1 && n.kernel_w == 1 && n.stride_h == 1 &&
         n.stride_w == 1 && n.dilation_h == 1 && n.dilation_w == 1 && n.groups == 1 &&
         n.pad_top == 0 && n.pad_right == 0 && n.pad_bottom == 0 && n.pad_left == 0;
}

void PointwiseWeights::Free::operator()(float* p) const { std::free(p); }

PointwiseWeights::PointwiseWeights(const float* filter, const float* bias, size_t out_channels,
                                   size_t in_channels, Isa isa)
    : isa_(isa), k_(in_channels), n_(out_channels), blocks_((out_channels + kBlock - 1) / kBlock) {
  if (isa == Isa::kBaseline || !CpuHas(isa))
    throw core::Error(std::string("nn: no 1x1 kernels of ours for ") + IsaName(isa) +
                      " on this CPU (its best: " + IsaName(BestIsa()) + ")");
  if (k_ == 0 || n_ == 0) throw core::Error("nn: a 1x1 convolution needs channels");
  packed_.reset(internal::AlignedZeroFloats(blocks_ * k_ * kBlock, "1x1 convolution weights"));
  bias_.reset(internal::AlignedZeroFloats(blocks_ * kBlock, "1x1 convolution weights"));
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
#if defined(P2CWS_NN_X86)
  const internal::PointwiseJob j{packed_.get(), bias_.get(), k_, n_, blocks_, out_min, out_max};
  switch (isa_) {
    case Isa::kAvx512:
      internal::PointwiseAvx512(j, x, residual, y, begin, end);
      return;
    case Isa::kAvx2:
      internal::PointwiseAvx2(j, x, residual, y, begin, end);
      return;
    default:
      break;
  }
#endif
  // Unreachable: the constructor accepts only a set this build and CPU have.
  throw core::Error(std::string("nn: no 1x1 kernels for ") + IsaName(isa_));
}

}  // namespace p2cws::nn
