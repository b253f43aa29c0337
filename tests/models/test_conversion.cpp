// The converted ONNX models, run by OpenCV DNN, against the original TF.js graphs' outputs
// (tests/fixtures/models, made by tools/reference/make_fixtures.sh with @tensorflow/tfjs 4.22.0).
// Tolerance per fixture: |got - ref| <= 1e-5 + 1e-3 * max|ref| (float16 weights are dequantised
// identically on both sides, so only float32 summation order differs; measured errors are about
// 100x below this — docs/MODELS.md). A wrong transpose, padding mode or resize mode gives
// relative errors of 0.2 to 10 (tools/reference/break_test.sh), far outside it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/test_paths.h"
#include "detect/detector.h"
#include "nn/model.h"
#include "pose/pose_estimator.h"

namespace p2cws {
namespace {

const std::string kFixtures = std::string(P2CWS_SOURCE_DIR) + "/tests/fixtures/models/";

struct Fixture {
  std::vector<int> dims;
  std::vector<float> data;
};

Fixture ReadF32(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "missing fixture " << path;
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic, 8), "P2CWSF32") << path;
  uint32_t nd = 0;
  in.read(reinterpret_cast<char*>(&nd), 4);
  Fixture f;
  size_t n = 1;
  for (uint32_t i = 0; i < nd && i < 8; ++i) {
    uint32_t d = 0;
    in.read(reinterpret_cast<char*>(&d), 4);
    f.dims.push_back(static_cast<int>(d));
    n *= d;
  }
  f.data.resize(n);
  in.read(reinterpret_cast<char*>(f.data.data()), static_cast<std::streamsize>(n * 4));
  EXPECT_TRUE(in) << "truncated fixture " << path;
  return f;
}

// xorshift32, seed 2463534242, one byte per step (top 8 bits): tests/fixtures/models/README.md.
cv::Mat RandomRgb(int size) {
  cv::Mat img(size, size, CV_8UC3);
  uint32_t x = 2463534242u;
  uint8_t* p = img.ptr<uint8_t>();
  for (size_t i = 0; i < img.total() * 3; ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    p[i] = static_cast<uint8_t>(x >> 24);
  }
  return img;
}

cv::Mat FixtureRgb(const std::string& name) {
  cv::Mat bgr = cv::imread(kFixtures + name, cv::IMREAD_COLOR);
  EXPECT_FALSE(bgr.empty()) << name;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

cv::Mat InputFor(const std::string& input, int size) {
  return input == "random"
             ? RandomRgb(size)
             : FixtureRgb(size == 512 ? "vtest_f200_full_512.png" : "vtest_f200_person_256.png");
}

// Runs `model` on one RGB image through the nn backend (the service's own path) and returns every
// output by name, in the file's (TF) element order.
std::map<std::string, std::vector<float>> RunModel(const std::string& model, const cv::Mat& rgb,
                                                   float scale, nn::Backend backend) {
  nn::ModelOptions o;
  o.backend = backend;
  auto m = nn::Model::Load(testing::Model(model + ".onnx"), o);
  nn::SetInputFromImage(rgb, scale, /*swap_rb=*/false, m->Input(), m->InputHeight(),
                        m->InputWidth());
  m->Run();
  std::map<std::string, std::vector<float>> outs;
  for (int i = 0; i < m->NumOutputs(); ++i) {
    outs[m->OutputName(i)].assign(m->Output(i), m->Output(i) + m->OutputCount(i));
  }
  return outs;
}

// Compares `got` (n values) with a fixture; returns the max error relative to max|ref|.
double Compare(const std::string& what, const float* got, size_t n, const Fixture& ref) {
  EXPECT_EQ(n, ref.data.size()) << what;
  double max_ref = 0, max_err = 0;
  for (float r : ref.data) max_ref = std::max(max_ref, std::abs(static_cast<double>(r)));
  const double tol = 1e-5 + 1e-3 * max_ref;
  size_t bad = 0;
  for (size_t i = 0; i < std::min(n, ref.data.size()); ++i) {
    const double e = std::abs(static_cast<double>(got[i]) - ref.data[i]);
    max_err = std::max(max_err, e);
    if (!(e <= tol)) ++bad;  // NaN counts as bad
  }
  EXPECT_EQ(bad, 0u) << what << ": " << bad << " of " << n << " values outside " << tol
                     << " (max error " << max_err << ", max |ref| " << max_ref << ")";
  const double rel = max_ref > 0 ? max_err / max_ref : max_err;
  // Printed for the record (docs/MODELS.md quotes these figures).
  std::printf("    %s: max_abs %.2e, rel %.2e\n", what.substr(what.rfind('/') + 1).c_str(), max_err,
              rel);
  return rel;
}

using Param = std::tuple<const char*, const char*, nn::Backend>;
class ConversionTest : public ::testing::TestWithParam<Param> {};

TEST_P(ConversionTest, MatchesTfjs) {
  const std::string model = std::get<0>(GetParam());
  const std::string input = std::get<1>(GetParam());
  const nn::Backend backend = std::get<2>(GetParam());
  P2CWS_REQUIRE_MODEL(testing::Model(model + ".onnx"));
  const std::string prefix = kFixtures + model + "." + input + ".";
  if (model == "centernet") {
    auto outs = RunModel(model, InputFor(input, 512), 1.0f, backend);
    const auto& kp = outs.at("tower_0_keypoints");  // [1,128,128,80] NHWC
    const auto& wh = outs.at("tower_0_wh");         // [1,128,128,4]
    ASSERT_EQ(kp.size(), 128u * 128 * 80);
    std::vector<float> c0(128 * 128), s97;
    for (size_t i = 0; i < c0.size(); ++i) c0[i] = kp[i * 80];
    for (size_t i = 0; i < kp.size(); i += 97) s97.push_back(kp[i]);
    Compare(prefix + "keypoints.c0", c0.data(), c0.size(),
            ReadF32(prefix + "tower_0_keypoints.c0.f32"));
    Compare(prefix + "keypoints.s97", s97.data(), s97.size(),
            ReadF32(prefix + "tower_0_keypoints.s97.f32"));
    Compare(prefix + "wh", wh.data(), wh.size(), ReadF32(prefix + "tower_0_wh.f32"));
  } else {
    auto outs = RunModel(model, InputFor(input, 256), 1 / 255.0f, backend);
    for (const char* o : {"ld_3d", "world_3d", "output_poseflag"}) {
      const auto& m = outs.at(o);
      Compare(prefix + o, m.data(), m.size(), ReadF32(prefix + o + ".f32"));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllShippedModels, ConversionTest,
                         ::testing::Combine(::testing::Values("centernet", "blazepose-lite",
                                                              "blazepose-full", "blazepose-heavy"),
                                            ::testing::Values("random", "vtest"),
                                            ::testing::Values(nn::Backend::kXnnpack,
                                                              nn::Backend::kOpenCv)),
                         [](const auto& info) {
                           std::string n = std::string(std::get<0>(info.param)) + "_" +
                                           std::get<1>(info.param) + "_" +
                                           nn::BackendName(std::get<2>(info.param));
                           for (char& c : n)
                             c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return n;
                         });

// The C++ CenterNet decoder against the graph's own decode (`tower_0/detections`, TF.js): every
// graph detection above the score threshold is found by DecodeCenterNet at the same box.
TEST(CenterNetDecoder, MatchesTheGraphsOwnDecode) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto outs = RunModel("centernet", InputFor("vtest", 512), 1.0f, nn::Backend::kOpenCv);
  const auto& kp = outs.at("tower_0_keypoints");
  const auto& wh = outs.at("tower_0_wh");
  const float thr = 0.2f;
  auto ours =
      detect::DecodeCenterNet(kp.data(), wh.data(), 128, 128, 80, 4.f, thr, 3, 1.f, 1.f, 1000);
  const Fixture ref = ReadF32(kFixtures + "centernet.vtest.tower_0_detections.f32");
  int checked = 0;
  for (int i = 0; i < 100; ++i) {
    const float* r = &ref.data[i * 6];  // x1, y1, x2, y2, score, class
    if (r[4] < thr + 1e-3f) continue;   // stay clear of the threshold edge
    ++checked;
    bool found = false;
    for (const auto& d : ours) {
      if (d.label == static_cast<int>(r[5]) && std::abs(d.box.x - r[0]) < 0.05f &&
          std::abs(d.box.y - r[1]) < 0.05f && std::abs(d.box.Right() - r[2]) < 0.05f &&
          std::abs(d.box.Bottom() - r[3]) < 0.05f && std::abs(d.score - r[4]) < 1e-3f) {
        found = true;
      }
    }
    EXPECT_TRUE(found) << "graph detection " << i << " class " << r[5] << " score " << r[4];
  }
  EXPECT_GE(checked, 6);  // vtest frame 200 has several people above 0.2
  int ours_above = 0;
  for (const auto& d : ours) ours_above += d.score >= thr + 1e-3f;
  EXPECT_EQ(ours_above, checked);  // and nothing the graph does not have
}

// The pose stage's own preprocessing (BGR crop -> RGB blob) gives the reference outputs.
TEST(PoseStage, RunMatchesTfjsOnTheRealCrop) {
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-full.onnx"));
  pose::PoseConfig c;
  c.variant = "full";
  auto est = pose::PoseEstimator::Create(c);
  cv::Mat bgr = cv::imread(kFixtures + "vtest_f200_person_256.png");
  auto r = est->Run(bgr);
  Compare("ld_3d", r.ld_3d.ptr<float>(), r.ld_3d.total(),
          ReadF32(kFixtures + "blazepose-full.vtest.ld_3d.f32"));
  EXPECT_GT(r.pose_flag, 0.9f);
}

}  // namespace
}  // namespace p2cws
