// nn/depthwise.h — our depthwise kernels (every set this CPU has) against the arithmetic they
// promise (XNNPACK's: bias first, one FMA per tap, taps column by column, padding taps adding x =
// 0), by equality: a wrong tap order, padding side, stride, strip edge or channel tail gives other
// numbers. The shipped models, ours against XNNPACK's kernels, are in test_pointwise.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

#include "nn/depthwise.h"
#include "test_isas.h"
#include "test_values.h"

namespace p2cws::nn {
namespace {

using testing::KernelIsas;
using testing::Values;

struct Case {
  size_t kernel, stride, pad_top, pad_left, pad_bottom, pad_right, in_h, in_w, channels, images;
};

std::vector<float> Reference(const Case& k, const std::vector<float>& x,
                             const std::vector<float>& w, const std::vector<float>& b, size_t out_h,
                             size_t out_w, float lo, float hi) {
  const size_t c = k.channels;
  std::vector<float> y(k.images * out_h * out_w * c);
  for (size_t n = 0; n < k.images; ++n) {
    for (size_t oy = 0; oy < out_h; ++oy) {
      for (size_t ox = 0; ox < out_w; ++ox) {
        for (size_t ch = 0; ch < c; ++ch) {
          float acc = b[ch];
          for (size_t kx = 0; kx < k.kernel; ++kx) {
            for (size_t ky = 0; ky < k.kernel; ++ky) {
              const long iy = static_cast<long>(oy * k.stride + ky) - static_cast<long>(k.pad_top);
              const long ix = static_cast<long>(ox * k.stride + kx) - static_cast<long>(k.pad_left);
              const bool inside = iy >= 0 && ix >= 0 && iy < static_cast<long>(k.in_h) &&
                                  ix < static_cast<long>(k.in_w);
              const float v = inside ? x[((n * k.in_h + iy) * k.in_w + ix) * c + ch] : 0.f;
              acc = std::fma(v, w[(ky * k.kernel + kx) * c + ch], acc);
            }
          }
          y[((n * out_h + oy) * out_w + ox) * c + ch] = std::min(std::max(acc, lo), hi);
        }
      }
    }
  }
  return y;
}

struct FreeFloats {
  void operator()(float* p) const { std::free(p); }
};

TEST(Depthwise, EqualsTheReferenceForKernelsStridesPadsAndTails) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  // Symmetric pads and TF's SAME pads for even sizes (the extra row and column at the bottom
  // and right); maps from 1x1 (every tap but the centre in the padding) to wider than a strip
  // group; channel counts with a cut last block (1, 24, 40) and exact ones (16); two images.
  const Case cases[] = {
      {3, 1, 1, 1, 1, 1, 1, 1, 16, 1},
      {3, 1, 1, 1, 1, 1, 5, 7, 24, 1},
      {3, 1, 1, 1, 1, 1, 9, 19, 40, 2},
      {3, 2, 0, 0, 1, 1, 8, 8, 24, 1},
      {3, 2, 1, 1, 1, 1, 16, 10, 16, 2},
      {5, 1, 2, 2, 2, 2, 1, 1, 1, 1},
      {5, 1, 2, 2, 2, 2, 2, 3, 24, 1},
      {5, 1, 2, 2, 2, 2, 16, 16, 40, 1},
      {5, 1, 2, 2, 2, 2, 11, 13, 16, 2},
      {5, 2, 2, 2, 2, 2, 16, 16, 24, 1},
      {5, 2, 1, 1, 2, 2, 12, 18, 40, 2},
      {5, 2, 2, 2, 2, 2, 7, 9, 17, 1},
      // AVX2's halves of a block: a cut first half (5), a full one (8), a cut second (12).
      {3, 1, 1, 1, 1, 1, 6, 9, 5, 1},
      {5, 1, 2, 2, 2, 2, 6, 6, 8, 1},
      {3, 2, 1, 1, 1, 1, 9, 11, 12, 1},
  };
  for (Isa isa : KernelIsas())
    for (const Case& k : cases) {
      const size_t out_h = (k.in_h + k.pad_top + k.pad_bottom - k.kernel) / k.stride + 1;
      const size_t out_w = (k.in_w + k.pad_left + k.pad_right - k.kernel) / k.stride + 1;
      const size_t c = k.channels;
      const auto x = Values(k.images * k.in_h * k.in_w * c, 3 + static_cast<uint32_t>(c));
      const auto w = Values(k.kernel * k.kernel * c, 5), b = Values(c, 7);
      DepthwiseShape s;
      s.kernel = k.kernel;
      s.stride = k.stride;
      s.pad_top = k.pad_top;
      s.pad_left = k.pad_left;
      s.channels = c;
      s.in_h = k.in_h;
      s.in_w = k.in_w;
      s.out_h = out_h;
      s.out_w = out_w;
      const DepthwiseWeights dw(w.data(), b.data(), s, isa);
      std::unique_ptr<float, FreeFloats> strip(static_cast<float*>(
          std::aligned_alloc(64, (dw.StripFloats() * sizeof(float) + 63) / 64 * 64)));
      const size_t rows = k.images * out_h;
      std::vector<float> y(rows * out_w * c + 16, 99.f);
      const float lo = -0.75f, hi = 1.5f;
      // In two pieces, cut inside the first image (as the backend's threads run it).
      dw.Run(x.data(), y.data(), 0, rows / 2, lo, hi, strip.get());
      dw.Run(x.data(), y.data(), rows / 2, rows, lo, hi, strip.get());
      const auto want = Reference(k, x, w, b, out_h, out_w, lo, hi);
      const std::string what = std::string(IsaName(isa)) + " kernel " + std::to_string(k.kernel) +
                               " stride " + std::to_string(k.stride) + " in " +
                               std::to_string(k.in_h) + "x" + std::to_string(k.in_w) + "x" +
                               std::to_string(c);
      for (size_t i = 0; i < want.size(); ++i) ASSERT_EQ(y[i], want[i]) << what << " at " << i;
      for (size_t i = want.size(); i < y.size(); ++i)
        ASSERT_EQ(y[i], 99.f) << what << " past the end";
    }
}

TEST(Depthwise, ShapesAndThePolicyOfWhereOursRun) {
  EXPECT_TRUE(DepthwiseWeights::Supports(3, 3, 2, 2));
  EXPECT_FALSE(DepthwiseWeights::Supports(3, 5, 1, 1));
  EXPECT_FALSE(DepthwiseWeights::Supports(7, 7, 1, 1));
  EXPECT_FALSE(DepthwiseWeights::Supports(3, 3, 1, 2));
  DepthwiseShape s;
  s.kernel = 5;
  s.stride = 2;
  s.out_w = 4;
  EXPECT_TRUE(DepthwiseWeights::Preferred(s));  // every 5x5
  s.kernel = 3;
  EXPECT_FALSE(DepthwiseWeights::Preferred(s));  // 3x3 stride 2: XNNPACK's
  s.stride = 1;
  EXPECT_FALSE(DepthwiseWeights::Preferred(s));  // 3x3 on a map 4 wide: XNNPACK's
  s.out_w = 8;
  EXPECT_TRUE(DepthwiseWeights::Preferred(s));
}

}  // namespace
}  // namespace p2cws::nn
