// nn: the ONNX reader, the NHWC lowering and its rewrites, and both backends, on small graphs
// whose outputs are computed by hand (a wrong padding side, kernel orientation, resize mode or
// concat layout gives other numbers), then on the shipped models (rewrites and concat modes
// change nothing, batching changes nothing).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "nn/model.h"
#include "nn/nhwc_graph.h"
#include "nn/onnx_graph.h"
#include "onnx_builder.h"

namespace p2cws::nn {
namespace {

using testing::Attr;
using testing::OnnxBuilder;

const std::vector<Backend> kBackends = {Backend::kXnnpack, Backend::kOpenCv};

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/p2cws_nn_" + std::to_string(getpid()) + "_" + name;
}

// Saves the model, runs it on `input` (NHWC) and returns output `index`.
std::vector<float> RunGraph(const OnnxBuilder& b, const std::string& name,
                            const std::vector<float>& input, Backend backend, int index = 0,
                            ConcatMode concat = ConcatMode::kSegments) {
  const std::string path = TempPath(name + ".onnx");
  b.Save(path);
  ModelOptions o;
  o.backend = backend;
  o.concat = concat;
  auto m = Model::Load(path, o);
  EXPECT_EQ(m->InputCount(), input.size());
  std::copy(input.begin(), input.end(), m->Input());
  m->Run();
  std::vector<float> out(m->Output(index), m->Output(index) + m->OutputCount(index));
  std::remove(path.c_str());
  return out;
}

NhwcGraph Lowered(const OnnxBuilder& b, bool optimize) {
  NhwcGraph g = LowerToNhwc(ParseOnnx(b.Bytes(), "test.onnx"), {});
  if (optimize) Optimize(&g);
  return g;
}

std::vector<float> Iota(size_t n, float first = 1.f) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = first + static_cast<float>(i);
  return v;
}

// --- Hand-computed graphs
// -------------------------------------------------------------------------

// 3x3 stride-2 convolution with TF's SAME pads for an even size: [top, left, bottom, right] =
// [0, 0, 1, 1], so the extra row/column is at the bottom/right; then Clip(0, 60).
OnnxBuilder AsymmetricConv() {
  OnnxBuilder b({1, 1, 4, 4});
  b.Init("w", {1, 1, 3, 3}, std::vector<float>(9, 1.f));
  b.Init("b", {1}, {0.5f});
  b.Node("Conv", {"input", "w", "b"}, "conv",
         {Attr::Is("kernel_shape", {3, 3}), Attr::Is("strides", {2, 2}),
          Attr::Is("pads", {0, 0, 1, 1})});
  b.Node("Clip", {"conv"}, "clip", {Attr::F("min", 0), Attr::F("max", 60)});
  b.Node("Transpose", {"clip"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Output("out", {1, 2, 2, 1});
  return b;
}

TEST(NnGraphs, ConvWithAsymmetricSamePadding) {
  // Input 1..16 row-major. Windows: rows 0-2 / 2-3 (+pad), cols likewise.
  // (0,0): 1+2+3+5+6+7+9+10+11 = 54; (0,1): 3+4+7+8+11+12 = 45; (1,0): 9+10+11+13+14+15 = 72
  // -> clipped to 60; (1,1): 11+12+15+16 = 54; all + 0.5 bias.
  for (Backend be : kBackends) {
    const auto out = RunGraph(AsymmetricConv(), "asym", Iota(16), be);
    EXPECT_EQ(out, (std::vector<float>{54.5f, 45.5f, 60.f, 54.5f})) << BackendName(be);
  }
  NhwcGraph g = Lowered(AsymmetricConv(), true);
  EXPECT_EQ(g.CountLive(OpKind::kClamp), 0u);  // fused into the convolution
  EXPECT_EQ(g.CountLive(OpKind::kConv), 1u);
}

TEST(NnGraphs, Depthwise5x5KernelOrientation) {
  OnnxBuilder b({1, 2, 5, 5});
  std::vector<float> w(2 * 25, 0.f);
  for (int i = 0; i < 25; ++i) w[i] = 1.f;  // channel 0: box filter
  w[25 + 12] = 2.f;                         // channel 1: 2 x centre tap ...
  w[25 + 0 * 5 + 4] = 1.f;                  // ... + tap at kernel row 0, column 4
  b.Init("w", {2, 1, 5, 5}, w);
  b.Node("Conv", {"input", "w"}, "dw",
         {Attr::I("group", 2), Attr::Is("kernel_shape", {5, 5}), Attr::Is("pads", {2, 2, 2, 2})});
  b.Node("Transpose", {"dw"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Output("out", {1, 5, 5, 2});
  // NHWC input: channel 0 = 1, channel 1 = 5y + x.
  std::vector<float> in(50);
  for (int p = 0; p < 25; ++p) {
    in[2 * p] = 1.f;
    in[2 * p + 1] = static_cast<float>(p);
  }
  for (Backend be : kBackends) {
    const auto out = RunGraph(b, "dw5", in, be);
    auto at = [&](int y, int x, int c) { return out[(y * 5 + x) * 2 + c]; };
    EXPECT_EQ(at(2, 2, 0), 25.f) << BackendName(be);
    EXPECT_EQ(at(0, 0, 0), 9.f) << BackendName(be);
    // out(y, x) = 2 in(y, x) + in(y - 2, x + 2): (2,2) -> 24 + 4; (4,0) -> 40 + 12.
    // Swapping kh and kw would read in(y + 2, x - 2) instead: 24 + 20 at (2,2).
    EXPECT_EQ(at(2, 2, 1), 28.f) << BackendName(be);
    EXPECT_EQ(at(4, 0, 1), 52.f) << BackendName(be);
    EXPECT_EQ(at(0, 0, 1), 0.f) << BackendName(be);  // tap lands in the padding
  }
  EXPECT_EQ(Lowered(b, false).CountLive(OpKind::kDepthwiseConv), 1u);
}

TEST(NnGraphs, ResizeCoordinateModes) {
  // Input [[0, 4], [8, 12]] = 8 r + 4 c, upsampled 2x2 -> 4x4: out = 8 R(y) + 4 R(x) with the
  // mode's source coordinate R clamped to [0, 1]:
  //   asymmetric (TF legacy): o / 2             -> 0, 0.5, 1, 1
  //   half_pixel:             (o + 0.5) / 2 - 0.5 -> 0, 0.25, 0.75, 1
  //   align_corners:          o / 3             -> 0, 1/3, 2/3, 1
  const std::vector<std::pair<std::string, std::vector<float>>> modes = {
      {"asymmetric", {0, 0.5f, 1, 1}},
      {"half_pixel", {0, 0.25f, 0.75f, 1}},
      {"align_corners", {0, 1 / 3.f, 2 / 3.f, 1}}};
  for (const auto& [mode, r] : modes) {
    OnnxBuilder b({1, 1, 2, 2});
    b.Init("roi", {0}, {});
    b.Init("scales", {0}, {});
    b.InitI64("sizes", {4}, {1, 1, 4, 4});
    b.Node("Resize", {"input", "roi", "scales", "sizes"}, "rs",
           {Attr::S("mode", "linear"), Attr::S("coordinate_transformation_mode", mode)});
    b.Node("Transpose", {"rs"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
    b.Output("out", {1, 4, 4, 1});
    for (Backend be : kBackends) {
      const auto out = RunGraph(b, "resize_" + mode, {0, 4, 8, 12}, be);
      for (int y = 0; y < 4; ++y) {
        for (int x = 0; x < 4; ++x) {
          EXPECT_NEAR(out[y * 4 + x], 8 * r[y] + 4 * r[x], 1e-5)
              << mode << " " << BackendName(be) << " " << y << "," << x;
        }
      }
    }
  }
}

TEST(NnGraphs, MaxPoolChannelPadMeanReshape) {
  OnnxBuilder b({1, 1, 4, 4});
  b.Node("MaxPool", {"input"}, "mp",
         {Attr::Is("kernel_shape", {2, 2}), Attr::Is("strides", {2, 2})});
  b.InitI64("pads", {8}, {0, 1, 0, 0, 0, 1, 0, 0});  // one zero channel before and after
  b.Node("Pad", {"mp", "pads"}, "pad", {Attr::S("mode", "constant")});
  b.Node("GlobalAveragePool", {"pad"}, "gap");
  b.InitI64("shape", {2}, {1, 3});
  b.Node("Reshape", {"gap", "shape"}, "out");
  b.Output("out", {1, 3});
  for (Backend be : kBackends) {
    // Max-pool of 1..16: 6, 8, 14, 16 -> mean 11.
    EXPECT_EQ(RunGraph(b, "mp", Iota(16), be), (std::vector<float>{0.f, 11.f, 0.f}))
        << BackendName(be);
  }
}

// Two branches (1x1 conv: 3 channels, 3x3 conv: 2 channels) concatenated along channels, then
// Relu and a 1x1 conv; outputs: the concat (NHWC) and the final conv.
OnnxBuilder ConcatGraph() {
  OnnxBuilder b({1, 2, 3, 3});
  std::vector<float> wa(6), wb(2 * 2 * 9), wc(2 * 5);
  for (size_t i = 0; i < wa.size(); ++i) wa[i] = 0.5f - 0.25f * static_cast<float>(i);
  for (size_t i = 0; i < wb.size(); ++i) wb[i] = std::sin(static_cast<float>(i));
  for (size_t i = 0; i < wc.size(); ++i) wc[i] = 0.1f * static_cast<float>(i) - 0.3f;
  b.Init("wa", {3, 2, 1, 1}, wa);
  b.Init("wb", {2, 2, 3, 3}, wb);
  b.Init("wc", {2, 5, 1, 1}, wc);
  b.Node("Conv", {"input", "wa"}, "a", {Attr::Is("kernel_shape", {1, 1})});
  b.Node("Conv", {"input", "wb"}, "b",
         {Attr::Is("kernel_shape", {3, 3}), Attr::Is("pads", {1, 1, 1, 1})});
  b.Node("Concat", {"a", "b"}, "cat", {Attr::I("axis", 1)});
  b.Node("Relu", {"cat"}, "relu");
  b.Node("Conv", {"relu", "wc"}, "c", {Attr::Is("kernel_shape", {1, 1})});
  b.Node("Transpose", {"cat"}, "cat_nhwc", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Node("Transpose", {"c"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Output("cat_nhwc", {1, 3, 3, 5});
  b.Output("out", {1, 3, 3, 2});
  return b;
}

TEST(NnGraphs, ConcatLayoutAndModes) {
  const auto in = Iota(18, -8.f);  // -8 .. 9, NHWC
  const auto cat_ref = RunGraph(ConcatGraph(), "cat_ref", in, Backend::kOpenCv, 0);
  const auto out_ref = RunGraph(ConcatGraph(), "out_ref", in, Backend::kOpenCv, 1);
  // Pixel 0, channels 0-2: the 1x1 branch = sum_i wa[o, i] * in[i] (in = -8, -7).
  for (int o = 0; o < 3; ++o) {
    EXPECT_NEAR(cat_ref[o], (0.5f - 0.5f * o) * -8 + (0.25f - 0.5f * o) * -7, 1e-5) << o;
  }
  for (ConcatMode mode : {ConcatMode::kSegments, ConcatMode::kPadAdd}) {
    const auto cat = RunGraph(ConcatGraph(), "cat", in, Backend::kXnnpack, 0, mode);
    const auto out = RunGraph(ConcatGraph(), "out", in, Backend::kXnnpack, 1, mode);
    ASSERT_EQ(cat.size(), cat_ref.size());
    for (size_t i = 0; i < cat.size(); ++i) EXPECT_NEAR(cat[i], cat_ref[i], 1e-4) << i;
    for (size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out[i], out_ref[i], 1e-4) << i;
  }
  // Both modes compute the same numbers exactly (x + 0 = x; a copy is a copy).
  EXPECT_EQ(RunGraph(ConcatGraph(), "o1", in, Backend::kXnnpack, 1, ConcatMode::kSegments),
            RunGraph(ConcatGraph(), "o2", in, Backend::kXnnpack, 1, ConcatMode::kPadAdd));
  NhwcGraph g = Lowered(ConcatGraph(), true);
  EliminateConcat(&g, ConcatMode::kPadAdd);
  EXPECT_EQ(g.CountLive(OpKind::kConcat), 0u);
  EXPECT_EQ(g.CountLive(OpKind::kPad), 2u);
}

TEST(NnGraphs, HardSwishIsFusedWithTheGraphsOwnConstant) {
  // MobileNetV3's hard-swish as TF.js stores it: x * c * relu6(x + 3), c = float16(1/6).
  const float c = 0.1666259765625f;
  OnnxBuilder b({1, 1, 2, 4});
  b.Init("c", {}, {c});
  b.Init("three", {}, {3.f});
  b.Init("w", {1, 1, 1, 1}, {2.f});
  b.Node("Mul", {"c", "input"}, "mul");
  b.Node("Add", {"input", "three"}, "add");
  b.Node("Clip", {"add"}, "relu6", {Attr::F("min", 0), Attr::F("max", 6)});
  b.Node("Mul", {"mul", "relu6"}, "hs");
  b.Node("Conv", {"hs", "w"}, "conv", {Attr::Is("kernel_shape", {1, 1})});
  b.Node("Transpose", {"conv"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Output("out", {1, 2, 4, 1});
  const std::vector<float> in = {-4, -3, -1.5f, 0, 0.5f, 2, 3, 4};
  for (Backend be : kBackends) {
    const auto out = RunGraph(b, "hs", in, be);
    for (size_t i = 0; i < in.size(); ++i) {
      const float x = in[i];
      EXPECT_NEAR(out[i], 2 * x * c * std::min(std::max(x + 3, 0.f), 6.f), 2e-6)
          << BackendName(be) << " x=" << x;
    }
  }
  NhwcGraph g = Lowered(b, true);
  EXPECT_EQ(g.CountLive(OpKind::kHardSwish), 1u);
  EXPECT_EQ(g.CountLive(OpKind::kMul), 0u);  // 6c folded into the convolution's weights
  EXPECT_EQ(g.CountLive(OpKind::kClamp), 0u);
  EXPECT_EQ(g.CountLive(OpKind::kAdd), 0u);
}

TEST(NnGraphs, BatchedRunEqualsSingleRuns) {
  const std::string path = TempPath("batch.onnx");
  ConcatGraph().Save(path);
  ModelOptions one, two;
  two.batch = 2;
  auto m1 = Model::Load(path, one);
  auto m2 = Model::Load(path, two);
  std::remove(path.c_str());
  const auto a = Iota(18, -8.f), b = Iota(18, 3.f);
  std::copy(a.begin(), a.end(), m2->Input());
  std::copy(b.begin(), b.end(), m2->Input() + 18);
  m2->Run();
  EXPECT_EQ(m2->OutputDims(1), (std::vector<int64_t>{2, 3, 3, 2}));
  for (int k = 0; k < 2; ++k) {
    const auto& in = k == 0 ? a : b;
    std::copy(in.begin(), in.end(), m1->Input());
    m1->Run();
    for (size_t i = 0; i < 18; ++i) EXPECT_NEAR(m2->Output(1)[k * 18 + i], m1->Output(1)[i], 1e-5);
  }
}

// --- Bad input
// ------------------------------------------------------------------------------------

TEST(NnErrors, UnsupportedOperatorNamesTheNode) {
  OnnxBuilder b({1, 1, 2, 2});
  b.Node("Softmax", {"input"}, "soft");
  b.Node("Transpose", {"soft"}, "out", {Attr::Is("perm", {0, 2, 3, 1})});
  b.Output("out", {1, 2, 2, 1});
  try {
    Lowered(b, false);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'soft' (Softmax)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.onnx"), std::string::npos) << e.what();
  }
}

TEST(NnErrors, NchwOutputAndTruncatedFile) {
  OnnxBuilder b({1, 1, 2, 2});
  b.Node("Relu", {"input"}, "out");
  b.Output("out", {1, 1, 2, 2});  // a 4-D output still in NCHW order
  EXPECT_THROW(Lowered(b, false), core::Error);
  const std::string bytes = AsymmetricConv().Bytes();
  for (size_t cut : {size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    try {
      ParseOnnx(bytes.substr(0, cut), "cut.onnx");
      FAIL() << "no error at cut " << cut;
    } catch (const core::Error& e) {
      EXPECT_NE(std::string(e.what()).find("cut.onnx"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(Model::Load("/nonexistent/model.onnx", {}), core::Error);
  EXPECT_THROW(ParseBackend("tensorrt", "pose.backend"), core::Error);
}

// --- The shipped models
// ---------------------------------------------------------------------------

cv::Mat Fixture(const std::string& name) {
  cv::Mat bgr = cv::imread(std::string(P2CWS_SOURCE_DIR) + "/tests/fixtures/models/" + name);
  EXPECT_FALSE(bgr.empty()) << name;
  return bgr;
}

std::vector<std::vector<float>> RunModel(const std::string& file, const cv::Mat& bgr, float scale,
                                         ModelOptions o) {
  auto m = Model::Load(testing::Model(file), o);
  SetInputFromImage(bgr, scale, true, m->Input(), m->InputHeight(), m->InputWidth());
  m->Run();
  std::vector<std::vector<float>> outs;
  outs.reserve(m->NumOutputs());
  for (int i = 0; i < m->NumOutputs(); ++i)
    outs.emplace_back(m->Output(i), m->Output(i) + m->OutputCount(i));
  return outs;
}

double MaxRel(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0, e = 0;
  for (size_t i = 0; i < b.size(); ++i) {
    m = std::max(m, std::abs(static_cast<double>(b[i])));
    e = std::max(e, std::abs(static_cast<double>(a[i]) - b[i]));
  }
  return m > 0 ? e / m : e;
}

TEST(NnShipped, RewritesChangeNothingAndRemoveWhatTheyFuse) {
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-lite.onnx"));
  const cv::Mat crop = Fixture("vtest_f200_person_256.png");
  ModelOptions plain;
  plain.optimize = false;
  const auto ref = RunModel("blazepose-lite.onnx", crop, 1 / 255.f, plain);
  const auto opt = RunModel("blazepose-lite.onnx", crop, 1 / 255.f, {});
  for (size_t i = 0; i < ref.size(); ++i) EXPECT_LT(MaxRel(opt[i], ref[i]), 1e-5) << i;
  NhwcGraph g = LowerToNhwc(ReadOnnx(testing::Model("blazepose-lite.onnx")), {});
  EXPECT_EQ(g.CountLive(OpKind::kPad), 5u);
  EXPECT_EQ(g.CountLive(OpKind::kClamp), 48u);
  Optimize(&g);
  EXPECT_EQ(g.CountLive(OpKind::kPad), 0u);    // all five in front of convolutions
  EXPECT_EQ(g.CountLive(OpKind::kClamp), 0u);  // every Relu6 follows a conv or an add
}

TEST(NnShipped, CenterNetConcatModesAgreeExactly) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const cv::Mat frame = Fixture("vtest_f200_full_512.png");
  ModelOptions seg, pad;
  pad.concat = ConcatMode::kPadAdd;
  const auto a = RunModel("centernet.onnx", frame, 1.f, seg);
  const auto b = RunModel("centernet.onnx", frame, 1.f, pad);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a, b);
  NhwcGraph g = LowerToNhwc(ReadOnnx(testing::Model("centernet.onnx")), {});
  Optimize(&g);
  EXPECT_EQ(g.CountLive(OpKind::kConcat), 3u);
  EXPECT_EQ(g.CountLive(OpKind::kHardSwish), 20u);  // the ONNX file's */hard_swish/mul_1 nodes
}

TEST(NnShipped, ManifestDefaultBackend) {
  EXPECT_EQ(ManifestBackend("/anywhere/blazepose-full.onnx"), "xnnpack");
  EXPECT_EQ(ManifestBackend("/anywhere/centernet.onnx"), "xnnpack");
  EXPECT_EQ(ManifestBackend("/anywhere/my-own-model.onnx"), "");
  // Another manifest through P2CWS_MANIFEST.
  const std::string path = TempPath("manifest");
  std::ofstream(path)
      << "models:\n  - name: x\n    onnx: blazepose-full.onnx\n    backend: opencv\n";
  setenv("P2CWS_MANIFEST", path.c_str(), 1);
  EXPECT_EQ(ManifestBackend("blazepose-full.onnx"), "opencv");
  std::ofstream(path) << "models:\n  - name: x\n    onnx: blazepose-full.onnx\n    backend: gpu\n";
  EXPECT_THROW(ManifestBackend("blazepose-full.onnx"), core::Error);
  unsetenv("P2CWS_MANIFEST");
  std::remove(path.c_str());
}

}  // namespace
}  // namespace p2cws::nn
