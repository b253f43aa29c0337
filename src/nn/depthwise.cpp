#include "nn/depthwise.h"

#include <cstdlib>
#include <string>

#include "core/error.h"
#include "nn/kernel_util.h"

namespace p2cws::nn {

namespace {
constexpr size_t kLanes = internal::kDepthwiseLanes;
constexpr size_t kBand = internal::kDepthwiseBand;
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
                                   const DepthwiseShape& shape, Isa isa)
    : s_(shape), isa_(isa), blocks_((shape.channels + kLanes - 1) / kLanes) {
  if (isa == Isa::kBaseline || !CpuHas(isa))
    throw core::Error(std::string("nn: no depthwise kernels of ours for ") + IsaName(isa) +
                      " on this CPU (its best: " + IsaName(BestIsa()) + ")");
  if (!Supports(s_.kernel, s_.kernel, s_.stride, s_.stride) || s_.channels == 0)
    throw core::Error("nn: no depthwise kernel for this shape");
  const size_t k = s_.kernel, c = s_.channels, taps = k * k;
  packed_.reset(
      internal::AlignedZeroFloats(blocks_ * taps * kLanes, "depthwise convolution weights"));
  bias_.reset(internal::AlignedZeroFloats(blocks_ * kLanes, "depthwise convolution weights"));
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
  if (end <= begin) return;
#if defined(P2CWS_NN_X86)
  const internal::DepthwiseJob j{s_, packed_.get(), bias_.get(), blocks_, out_min, out_max};
  switch (isa_) {
    case Isa::kAvx512:
      internal::DepthwiseAvx512(j, x, y, begin, end, strip);
      return;
    case Isa::kAvx2:
      internal::DepthwiseAvx2(j, x, y, begin, end, strip);
      return;
    default:
      break;
  }
#endif
  // Unreachable: the constructor accepts only a set this build and CPU have.
  throw core::Error(std::string("nn: no depthwise kernels for ") + IsaName(isa_));
}

}  // namespace p2cws::nn
