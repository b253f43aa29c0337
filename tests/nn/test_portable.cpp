// The nn library as a processor without our kernels builds it (ARM; P2CWS_NN_X86_KERNELS=OFF:
// src/nn/CMakeLists.txt), run on this machine: only baseline exists, every layer runs on
// XNNPACK's kernels, a request for an x86 set is refused naming the CPU's best, and the shipped
// pose model still computes what OpenCV DNN (the reference backend) computes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "common/test_paths.h"
#include "core/error.h"
#include "nn/depthwise.h"
#include "nn/isa.h"
#include "nn/model.h"
#include "nn/pointwise.h"

namespace p2cws::nn {
namespace {

TEST(Portable, OnlyBaselineExistsAndIsSelected) {
  EXPECT_EQ(IsasOfThisCpu(), std::vector<Isa>{Isa::kBaseline});
  EXPECT_EQ(BestIsa(), Isa::kBaseline);
  EXPECT_FALSE(CpuHas(Isa::kAvx2));
  EXPECT_FALSE(CpuHas(Isa::kAvx512));
  EXPECT_EQ(SelectedIsa(), Isa::kBaseline);
  EXPECT_NE(DescribeIsas().find("baseline (baseline selected)"), std::string::npos)
      << DescribeIsas();
}

TEST(Portable, RequestsForX86SetsAreRefusedNamingTheBest) {
  setenv("P2CWS_NN_ISA", "avx2", 1);
  try {
    SelectedIsa();
    ADD_FAILURE() << "avx2 selected in a build without its kernels";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("its best is baseline"), std::string::npos) << e.what();
  }
  unsetenv("P2CWS_NN_ISA");
  const std::vector<float> w(8, 0.5f), b(2, 0.f);
  EXPECT_THROW(PointwiseWeights(w.data(), b.data(), 2, 4, Isa::kAvx2), core::Error);
  DepthwiseShape s;
  s.channels = 1;
  s.in_h = s.in_w = s.out_h = s.out_w = 3;
  const std::vector<float> dw(9, 0.5f);
  EXPECT_THROW(DepthwiseWeights(dw.data(), b.data(), s, Isa::kAvx512), core::Error);
}

TEST(Portable, BlazePoseRunsOnXnnpackAloneAndMatchesTheReference) {
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-lite.onnx"));
  const cv::Mat bgr = cv::imread(std::string(P2CWS_SOURCE_DIR) +
                                 "/tests/fixtures/models/vtest_f200_person_256.png");
  ASSERT_FALSE(bgr.empty());
  ModelOptions x, o;
  o.backend = Backend::kOpenCv;
  auto a = Model::Load(testing::Model("blazepose-lite.onnx"), x);
  auto ref = Model::Load(testing::Model("blazepose-lite.onnx"), o);
  EXPECT_EQ(a->KernelIsa(), Isa::kBaseline);
  EXPECT_EQ(a->PointwiseSteps() + a->DepthwiseSteps(), 0);
  for (Model* m : {a.get(), ref.get()}) {
    SetInputFromImage(bgr, 1 / 255.f, true, m->Input(), m->InputHeight(), m->InputWidth());
    m->Run();
  }
  ASSERT_EQ(a->NumOutputs(), ref->NumOutputs());
  for (int i = 0; i < a->NumOutputs(); ++i) {
    const int j = ref->FindOutput(a->OutputName(i));
    ASSERT_GE(j, 0) << a->OutputName(i);
    ASSERT_EQ(a->OutputCount(i), ref->OutputCount(j));
    double worst = 0, scale = 1e-6;
    for (size_t k = 0; k < a->OutputCount(i); ++k) {
      worst = std::max(worst, std::abs(double(a->Output(i)[k]) - ref->Output(j)[k]));
      scale = std::max(scale, std::abs(double(ref->Output(j)[k])));
    }
    // The two backends sum float32 products in other orders: equal within 1e-4 of the output's
    // largest magnitude; a layer run wrong (or skipped) is off by the output's own size.
    EXPECT_LE(worst, 1e-4 * scale) << a->OutputName(i);
  }
}

}  // namespace
}  // namespace p2cws::nn
