// nn/pointwise.h — our 1x1 convolution kernels (every set this CPU has: nn/isa.h), and the
// XNNPACK backend's use of them.
// The kernels promise XNNPACK's arithmetic exactly (bias first, one FMA per input channel in
// order, the residual added to the rounded sum, then the clamp), so every check here is
// equality, not a tolerance: a wrong lane, tail, packing or fusion gives other numbers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "nn/model.h"
#include "nn/pointwise.h"
#include "onnx_builder.h"
#include "test_isas.h"
#include "test_values.h"

namespace p2cws::nn {
namespace {

using testing::Attr;
using testing::OnnxBuilder;

constexpr float kInf = std::numeric_limits<float>::infinity();

using testing::KernelIsas;
using testing::Values;

// The promised arithmetic, one output at a time.
std::vector<float> Reference(const std::vector<float>& x, const std::vector<float>& w,
                             const std::vector<float>& bias, const float* residual, size_t m,
                             size_t n, size_t k, float lo, float hi) {
  std::vector<float> y(m * n);
  for (size_t i = 0; i < m; ++i) {
    for (size_t o = 0; o < n; ++o) {
      float acc = bias[o];
      for (size_t j = 0; j < k; ++j) acc = std::fma(x[i * k + j], w[o * k + j], acc);
      if (residual) acc += residual[i * n + o];
      y[i * n + o] = std::min(std::max(acc, lo), hi);
    }
  }
  return y;
}

TEST(Pointwise, EqualsTheReferenceForEveryTileAndTail) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  // Rows: below, at and past the 6-, 8- and 16-row tiles. Channels: a narrow last block (1, 4,
  // 16), a masked wide one (17, 24, 88), exact blocks (32, 64), both kinds after full blocks (48,
  // 80, 120), and AVX2's half vectors (8, 9, 12).
  const size_t kRows[] = {1, 5, 6, 7, 8, 9, 12, 15, 16, 17, 31, 33, 70};
  const size_t kOut[] = {1, 4, 8, 9, 12, 16, 17, 24, 32, 48, 64, 80, 88, 120};
  const size_t kIn[] = {1, 3, 24, 97};
  for (Isa isa : KernelIsas()) {
    SCOPED_TRACE(IsaName(isa));
    int cases = 0;
    for (size_t m : kRows) {
      for (size_t n : kOut) {
        for (size_t k : kIn) {
          const auto x = Values(m * k, 1 + m), w = Values(n * k, 7 + n), b = Values(n, 11 + k);
          const auto r = Values(m * n, 13);
          const PointwiseWeights pw(w.data(), b.data(), n, k, isa);
          for (int variant = 0; variant < 2; ++variant) {
            const bool with_residual = variant == 1;
            const float lo = with_residual ? -kInf : 0.f, hi = with_residual ? kInf : 0.5f;
            // Sentinels after the output: a store past the last channel of the last row shows.
            std::vector<float> y(m * n + 32, 1234.5f);
            pw.Run(x.data(), with_residual ? r.data() : nullptr, y.data(), 0, m, lo, hi);
            const auto want =
                Reference(x, w, b, with_residual ? r.data() : nullptr, m, n, k, lo, hi);
            for (size_t i = 0; i < m * n; ++i) {
              ASSERT_EQ(y[i], want[i]) << "m=" << m << " n=" << n << " k=" << k
                                       << " residual=" << with_residual << " at " << i;
            }
            for (size_t i = m * n; i < y.size(); ++i)
              ASSERT_EQ(y[i], 1234.5f) << "wrote past the end";
            ++cases;
          }
        }
      }
    }
    EXPECT_EQ(cases, 13 * 14 * 4 * 2);
  }
}

TEST(Pointwise, RowRangesComposeToTheWholeRun) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  // The backend's threads each run a range of pixels: pieces must give the whole run's bytes.
  const size_t m = 75, n = 40, k = 19;
  const auto x = Values(m * k, 3), w = Values(n * k, 5), b = Values(n, 9);
  for (Isa isa : KernelIsas()) {
    SCOPED_TRACE(IsaName(isa));
    const PointwiseWeights pw(w.data(), b.data(), n, k, isa);
    std::vector<float> whole(m * n), pieces(m * n, 0.f);
    pw.Run(x.data(), nullptr, whole.data(), 0, m, -kInf, kInf);
    const size_t cuts[] = {0, 5, 21, 37, 64, 75};
    for (size_t c = 0; c + 1 < std::size(cuts); ++c)
      pw.Run(x.data(), nullptr, pieces.data(), cuts[c], cuts[c + 1], -kInf, kInf);
    EXPECT_EQ(pieces, whole);
  }
}

TEST(Pointwise, WeightsForASetTheCpuLacksAreRefused) {
  const auto w = Values(8, 1), b = Values(2, 2);
  try {
    const PointwiseWeights pw(w.data(), b.data(), 2, 4, Isa::kBaseline);
    FAIL() << "baseline has no kernels of ours";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("baseline"), std::string::npos) << e.what();
  }
  for (Isa isa : {Isa::kAvx2, Isa::kAvx512}) {
    if (CpuHas(isa)) continue;
    EXPECT_THROW(PointwiseWeights(w.data(), b.data(), 2, 4, isa), core::Error) << IsaName(isa);
  }
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/p2cws_pw_" + std::to_string(getpid()) + "_" + name;
}

// Conv 1x1 (2 -> 2 channels) -> Add(input) -> Relu: a residual block, outputs by hand.
// second_use: the convolution's output is also a graph output, so the Add cannot absorb it.
OnnxBuilder ResidualBlock(bool second_use) {
  OnnxBuilder b({1, 2, 1, 3});
  // y0 = 1 x0 + 2 x1 + 0.5, y1 = -1 x0 + 0 x1 - 1
  b.Init("w", {2, 2, 1, 1}, {1.f, 2.f, -1.f, 0.f});
  b.Init("b", {2}, {0.5f, -1.f});
  b.Node("Conv", {"input", "w", "b"}, "conv", {Attr::Is("kernel_shape", {1, 1})});
  b.Node("Add", {"conv", "input"}, "add");
  b.Node("Relu", {"add"}, "relu");
  b.Node("Transpose", {"relu"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Output("out", {1, 1, 3, 2});
  if (second_use) {
    b.Node("Transpose", {"conv"}, "conv_nhwc", {Attr::Is("perm", {0, 2, 3, 1})});
    b.Output("conv_nhwc", {1, 1, 3, 2});
  }
  return b;
}

struct Ran {
  std::vector<float> out;
  int steps = 0, fused = 0;
};

Ran RunBlock(bool second_use, bool own, Isa isa) {
  const std::string path = TempPath(std::string("block") + (second_use ? "2" : "1") + ".onnx");
  ResidualBlock(second_use).Save(path);
  ModelOptions o;
  o.own_pointwise = own;
  o.isa = isa;
  auto m = Model::Load(path, o);
  std::remove(path.c_str());
  // NHWC pixels (x0, x1): (1, 2), (-3, 1), (0, -4).
  const float in[] = {1, 2, -3, 1, 0, -4};
  std::copy(std::begin(in), std::end(in), m->Input());
  m->Run();
  return {std::vector<float>(m->Output(0), m->Output(0) + 6), m->PointwiseSteps(), m->FusedAdds()};
}

TEST(Pointwise, ResidualAddIsFusedOnlyWhenTheConvolutionHasNoOtherUse) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  // conv: (1,2) -> (5.5, -2); (-3,1) -> (-0.5, 2); (0,-4) -> (-7.5, -1).
  // + input, relu: (6.5, 0), (0, 3), (0, 0).
  const std::vector<float> want = {6.5f, 0.f, 0.f, 3.f, 0.f, 0.f};
  for (Isa isa : KernelIsas()) {
    SCOPED_TRACE(IsaName(isa));
    const Ran fused = RunBlock(false, true, isa);
    EXPECT_EQ(fused.out, want);
    EXPECT_EQ(fused.steps, 1);
    EXPECT_EQ(fused.fused, 1);
    const Ran shared = RunBlock(true, true, isa);  // conv output read twice: the Add stays theirs
    EXPECT_EQ(shared.out, want);
    EXPECT_EQ(shared.steps, 1);
    EXPECT_EQ(shared.fused, 0);
  }
  const Ran theirs = RunBlock(false, false, BestIsa());
  EXPECT_EQ(theirs.out, want);
  EXPECT_EQ(theirs.steps, 0);
  const Ran baseline = RunBlock(false, true, Isa::kBaseline);
  EXPECT_EQ(baseline.out, want);
  EXPECT_EQ(baseline.steps, 0);
}

// The shipped models, our kernels (1x1 and depthwise, nn/depthwise.h) of every set this CPU has
// against XNNPACK's own for the same graph: equal bit for bit. Baseline runs none of ours.
void ExpectSameAsXnnpackKernels(const std::string& file, const std::string& fixture, float scale,
                                int want_steps, int want_fused, int want_depthwise, int threads) {
  P2CWS_REQUIRE_MODEL(testing::Model(file));
  const cv::Mat bgr =
      cv::imread(std::string(P2CWS_SOURCE_DIR) + "/tests/fixtures/models/" + fixture);
  ASSERT_FALSE(bgr.empty()) << fixture;
  ModelOptions theirs;
  theirs.num_threads = threads;
  theirs.own_pointwise = theirs.own_depthwise = false;
  auto b = Model::Load(testing::Model(file), theirs);
  EXPECT_EQ(b->PointwiseSteps(), 0);
  EXPECT_EQ(b->DepthwiseSteps(), 0);
  EXPECT_EQ(b->KernelIsa(), Isa::kBaseline);
  SetInputFromImage(bgr, scale, true, b->Input(), b->InputHeight(), b->InputWidth());
  b->Run();
  for (Isa isa : IsasOfThisCpu()) {
    SCOPED_TRACE(IsaName(isa));
    ModelOptions ours;
    ours.num_threads = threads;
    ours.isa = isa;
    auto a = Model::Load(testing::Model(file), ours);
    const bool own = isa != Isa::kBaseline;
    EXPECT_EQ(a->KernelIsa(), isa);
    EXPECT_EQ(a->PointwiseSteps(), own ? want_steps : 0);
    EXPECT_EQ(a->FusedAdds(), own ? want_fused : 0);
    EXPECT_EQ(a->DepthwiseSteps(), own ? want_depthwise : 0);
    SetInputFromImage(bgr, scale, true, a->Input(), a->InputHeight(), a->InputWidth());
    a->Run();
    for (int i = 0; i < a->NumOutputs(); ++i) {
      const std::vector<float> x(a->Output(i), a->Output(i) + a->OutputCount(i));
      const std::vector<float> y(b->Output(i), b->Output(i) + b->OutputCount(i));
      EXPECT_EQ(x, y) << file << " output " << a->OutputName(i);
    }
  }
}

TEST(OwnKernelsShipped, BlazePoseFullEqualsXnnpacksKernels) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  // 42 of its 43 convolutions are 1x1, 20 of them feeding a residual Add; 15 of its 28
  // depthwise convolutions are 5x5 or 3x3 stride 1 on maps at least 8 wide.
  ExpectSameAsXnnpackKernels("blazepose-full.onnx", "vtest_f200_person_256.png", 1 / 255.f, 42, 20,
                             15, 1);
}

TEST(OwnKernelsShipped, BlazePoseLiteOnTwoThreadsEqualsXnnpacksKernels) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  ExpectSameAsXnnpackKernels("blazepose-lite.onnx", "vtest_f200_person_256.png", 1 / 255.f, 38, 16,
                             15, 2);
}

TEST(OwnKernelsShipped, CenterNetEqualsXnnpacksKernels) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  ExpectSameAsXnnpackKernels("centernet.onnx", "vtest_f200_full_512.png", 1.f, 62, 13, 24, 1);
}

TEST(OwnKernelsShipped, EnvironmentSwitchesChooseTheKernelSet) {
  P2CWS_REQUIRE_KERNEL_ISAS();
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-lite.onnx"));
  const std::string lite = testing::Model("blazepose-lite.onnx");
  setenv("P2CWS_NN_OWN_KERNELS", "0", 1);
  auto off = Model::Load(lite, {});
  unsetenv("P2CWS_NN_OWN_KERNELS");
  EXPECT_EQ(off->PointwiseSteps() + off->DepthwiseSteps(), 0);
  EXPECT_EQ(off->KernelIsa(), Isa::kBaseline);
  auto best = Model::Load(lite, {});
  EXPECT_EQ(best->PointwiseSteps(), 38);
  EXPECT_EQ(best->DepthwiseSteps(), 15);
  EXPECT_EQ(best->KernelIsa(), BestIsa());
  for (Isa isa : IsasOfThisCpu()) {
    setenv("P2CWS_NN_ISA", IsaName(isa), 1);
    auto m = Model::Load(lite, {});
    EXPECT_EQ(m->KernelIsa(), isa);
    EXPECT_EQ(m->PointwiseSteps(), isa == Isa::kBaseline ? 0 : 38) << IsaName(isa);
  }
  // A set above this CPU's: refused at load, naming the request and the CPU's best.
  for (Isa isa : {Isa::kAvx512, Isa::kAvx2}) {
    if (CpuHas(isa)) continue;
    setenv("P2CWS_NN_ISA", IsaName(isa), 1);
    try {
      Model::Load(lite, {});
      ADD_FAILURE() << IsaName(isa) << " loaded on a CPU without it";
    } catch (const core::Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("P2CWS_NN_ISA=") + IsaName(isa)), std::string::npos) << what;
      EXPECT_NE(what.find(std::string("best is ") + IsaName(BestIsa())), std::string::npos) << what;
    }
  }
  setenv("P2CWS_NN_ISA", "sse9", 1);
  EXPECT_THROW(Model::Load(lite, {}), core::Error);
  unsetenv("P2CWS_NN_ISA");
}

TEST(Isa, NamesParseAndTheCpuListIsOrdered) {
  for (Isa isa : {Isa::kBaseline, Isa::kAvx2, Isa::kAvx512}) {
    Isa back = Isa::kBaseline;
    ASSERT_TRUE(ParseIsa(IsaName(isa), &back)) << IsaName(isa);
    EXPECT_EQ(back, isa);
  }
  Isa unused = Isa::kAvx2;
  EXPECT_FALSE(ParseIsa("AVX2", &unused));
  EXPECT_FALSE(ParseIsa("", &unused));
  const std::vector<Isa> have = IsasOfThisCpu();
  ASSERT_FALSE(have.empty());
  EXPECT_EQ(have.back(), Isa::kBaseline);
  EXPECT_EQ(have.front(), BestIsa());
  for (size_t i = 1; i < have.size(); ++i) EXPECT_GT(have[i - 1], have[i]);
  // AVX-512F CPUs all have AVX2 + FMA: the lower set is there to test on them.
  if (CpuHas(Isa::kAvx512)) {
    EXPECT_TRUE(CpuHas(Isa::kAvx2));
  }
  EXPECT_NE(DescribeIsas().find(std::string("(") + IsaName(BestIsa()) + " selected)"),
            std::string::npos)
      << DescribeIsas();
}

}  // namespace
}  // namespace p2cws::nn
