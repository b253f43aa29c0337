// Decoding logic of the detectors on hand-made tensors and self-written tiny networks.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "detect/detector.h"

namespace p2cws::detect {
namespace {

TEST(CocoMapping, PaperClasses) {
  const auto& l = CocoLabels();
  ASSERT_EQ(l.size(), 80u);
  EXPECT_EQ(MapLabel(l[0]), core::ObjectClass::kPerson);
  EXPECT_EQ(MapLabel(l[1]), core::ObjectClass::kCyclist);  // bicycle
  EXPECT_EQ(MapLabel(l[2]), core::ObjectClass::kCar);
  EXPECT_EQ(MapLabel(l[3]), core::ObjectClass::kCyclist);  // motorcycle
  EXPECT_EQ(MapLabel(l[5]), core::ObjectClass::kBus);
  EXPECT_EQ(MapLabel(l[7]), core::ObjectClass::kTruck);
  EXPECT_FALSE(MapLabel(l[6]).has_value());   // train
  EXPECT_FALSE(MapLabel(l[16]).has_value());  // dog
}

// Heatmap 8x8 with 2 classes; wh (l, t, r, b) in input pixels; stride 4.
TEST(CenterNetDecode, PeaksAndBoxesHandComputed) {
  const int H = 8, W = 8, C = 2;
  std::vector<float> heat(H * W * C, 0.f), wh(H * W * 4, 0.f);
  auto set = [&](int y, int x, int c, float s) { heat[(y * W + x) * C + c] = s; };
  auto setwh = [&](int y, int x, float l, float t, float r, float b) {
    float* d = &wh[(y * W + x) * 4];
    d[0] = l, d[1] = t, d[2] = r, d[3] = b;
  };
  set(2, 3, 0, 0.9f);  // peak
  set(2, 4, 0, 0.6f);  // neighbour of the peak: suppressed by the 3x3 max
  set(6, 6, 0, 0.5f);  // second peak, far away
  set(5, 1, 1, 0.8f);  // class 1 peak
  set(0, 0, 1, 0.2f);  // below threshold
  setwh(2, 3, 2, 3, 4, 5);
  setwh(6, 6, 1, 1, 1, 1);
  setwh(5, 1, 0.5f, 0.5f, 0.5f, 0.5f);
  // Frame twice the input size in x, same in y.
  auto dets = DecodeCenterNet(heat.data(), wh.data(), H, W, C, 4.f, 0.3f, 3, 2.f, 1.f, 100);
  ASSERT_EQ(dets.size(), 3u);
  EXPECT_EQ(dets[0].label, 0);
  EXPECT_FLOAT_EQ(dets[0].score, 0.9f);
  // x1 = 4*3 - 2 = 10 -> 20 in frame; y1 = 4*2 - 3 = 5; x2 = 12 + 4 = 16 -> 32; y2 = 8 + 5 = 13.
  EXPECT_FLOAT_EQ(dets[0].box.x, 20.f);
  EXPECT_FLOAT_EQ(dets[0].box.y, 5.f);
  EXPECT_FLOAT_EQ(dets[0].box.w, 12.f);
  EXPECT_FLOAT_EQ(dets[0].box.h, 8.f);
  EXPECT_EQ(dets[1].label, 1);
  EXPECT_FLOAT_EQ(dets[1].box.x, 2.f * (4 * 1 - 0.5f));
  EXPECT_FLOAT_EQ(dets[2].score, 0.5f);
  EXPECT_FLOAT_EQ(dets[2].box.y, 23.f);
}

TEST(CenterNetDecode, PlateauAndNanAreHandled) {
  const int H = 4, W = 4, C = 1;
  std::vector<float> heat(H * W, 0.f), wh(H * W * 4, 1.f);
  heat[5] = heat[6] = 0.7f;  // equal neighbours: both are peaks (TF's Equal keeps ties)
  heat[15] = std::nanf("");
  auto dets = DecodeCenterNet(heat.data(), wh.data(), H, W, C, 4.f, 0.3f, 3, 1.f, 1.f, 100);
  EXPECT_EQ(dets.size(), 2u);
}

TEST(Nms, PerClassGreedy) {
  std::vector<RawDetection> d = {
      {{0, 0, 10, 10}, 0, 0.9f},   // kept
      {{1, 1, 10, 10}, 0, 0.8f},   // IoU 0.68 with the first: suppressed
      {{1, 1, 10, 10}, 1, 0.7f},   // other class: kept
      {{50, 50, 10, 10}, 0, 0.6f}  // far: kept
  };
  auto k = NmsPerClass(d, 0.5f, 10);
  ASSERT_EQ(k.size(), 3u);
  EXPECT_FLOAT_EQ(k[1].score, 0.7f);
  EXPECT_EQ(NmsPerClass(d, 0.5f, 2).size(), 2u);
}

// A Darknet YOLO written by the test: conv 1x1 with zero weights, so every cell outputs the
// biases; maxpool to a 2x2 grid; [yolo] with 3 anchors and 1 class. Every box is then known:
//   cx = (col + sigmoid(0)) / 2, w = exp(0) * anchor_w / 64, obj = sigmoid(bias_o), cls =
//   sigmoid(10)
class TinyDarknet : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() / ("p2cws_tiny_yolo_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    cfg_ = (dir_ / "tiny.cfg").string();
    weights_ = (dir_ / "tiny.weights").string();
    std::ofstream(cfg_)
        << "[net]\nwidth=64\nheight=64\nchannels=3\n\n"
           "[maxpool]\nsize=32\nstride=32\n\n"
           "[convolutional]\nfilters=18\nsize=1\nstride=1\npad=0\nactivation=linear\n\n"
           "[yolo]\nmask=0,1,2\nanchors=10,14, 23,27, 20,20\nclasses=1\nnum=3\n";
    std::ofstream w(weights_, std::ios::binary);
    const int32_t header[3] = {0, 2, 0};
    const uint64_t seen = 0;
    w.write(reinterpret_cast<const char*>(header), sizeof(header));
    w.write(reinterpret_cast<const char*>(&seen), sizeof(seen));
    // Biases per anchor: tx, ty, tw, th, objectness, class.
    const float obj[3] = {3.f, -5.f, 0.f};
    std::vector<float> bias;
    for (float o : obj) {
      for (float v : {0.f, 0.f, 0.f, 0.f, o, 10.f}) bias.push_back(v);
    }
    w.write(reinterpret_cast<const char*>(bias.data()), bias.size() * sizeof(float));
    std::vector<float> weights(18 * 3, 0.f);
    w.write(reinterpret_cast<const char*>(weights.data()), weights.size() * sizeof(float));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  std::string cfg_, weights_;
};

TEST_F(TinyDarknet, DecodesKnownBoxes) {
  DetectorConfig c;
  c.kind = "yolo-darknet";
  c.model_path = cfg_;
  c.weights_path = weights_;
  c.input_width = c.input_height = 64;
  c.labels = {"person"};
  c.score_threshold = 0.3f;
  auto det = Detector::Create(c);
  cv::Mat image(96, 128, CV_8UC3, cv::Scalar(40, 80, 120));
  auto d = det->Detect(image);
  // Anchor 0 (obj 0.953) and anchor 2 (obj 0.5) pass in each of 4 cells; anchor 1 (0.0067) not.
  ASSERT_EQ(d.size(), 8u);
  const float s0 = 1 / (1 + std::exp(-3.f)) * (1 / (1 + std::exp(-10.f)));
  EXPECT_NEAR(d[0].score, s0, 1e-4);
  EXPECT_EQ(d[0].cls, core::ObjectClass::kPerson);
  int small = 0;
  for (const auto& x : d) {
    const float cx = x.box.CenterX(), cy = x.box.CenterY();
    EXPECT_TRUE(std::abs(cx - 32) < 0.5 || std::abs(cx - 96) < 0.5) << cx;
    EXPECT_TRUE(std::abs(cy - 24) < 0.5 || std::abs(cy - 72) < 0.5) << cy;
    if (std::abs(x.score - s0) < 1e-4) {
      ++small;
      EXPECT_NEAR(x.box.w, 10.f / 64 * 128, 0.05);  // anchor 10x14, stretched to the frame
      EXPECT_NEAR(x.box.h, 14.f / 64 * 96, 0.05);
    } else {
      EXPECT_NEAR(x.score, 0.5f, 1e-3);
      EXPECT_NEAR(x.box.w, 20.f / 64 * 128, 0.05);
      EXPECT_NEAR(x.box.h, 20.f / 64 * 96, 0.05);
    }
  }
  EXPECT_EQ(small, 4);
}

// Ultralytics-style YOLO ONNX exports (v5 [1,N,5+C], v8 [1,4+C,N]) from a tiny model the test
// writes (tests/detect/make_tiny_yolo_onnx.py): each 8x8-pixel cell emits a box centred at
// (R, G) of its top-left pixel (0..255 = input pixels), 10x20, class-0 score B/255. Two painted
// cells give two known boxes; every other cell scores 0.
class TinyYoloOnnx : public ::testing::TestWithParam<const char*> {};

TEST_P(TinyYoloOnnx, DecodesKnownBoxes) {
  const std::string layout = GetParam();
  const std::string model =
      (std::filesystem::temp_directory_path() /
       ("p2cws_tiny_yolo_" + layout + "_" + std::to_string(::getpid()) + ".onnx"))
          .string();
  const std::string cmd = "/usr/bin/python3 " + std::string(P2CWS_SOURCE_DIR) +
                          "/tests/detect/make_tiny_yolo_onnx.py " + layout + " " + model;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << " (needs python3-onnx, installed by setup)";
  DetectorConfig c;
  c.kind = "yolo-onnx";
  c.model_path = model;
  c.input_width = c.input_height = 64;
  c.labels = {"person"};
  c.score_threshold = 0.5f;
  auto det = Detector::Create(c);
  // 64x64 frame: letterbox scale 1, no padding. BGR pixel (B, G, R).
  cv::Mat img(64, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  img.at<cv::Vec3b>(8, 16) = cv::Vec3b(230, 30, 20);   // cell (1,2): centre (20,30), score 0.902
  img.at<cv::Vec3b>(40, 48) = cv::Vec3b(153, 45, 50);  // cell (5,6): centre (50,45), score 0.6
  img.at<cv::Vec3b>(56, 0) = cv::Vec3b(100, 10, 10);   // score 0.39: below the threshold
  auto d = det->Detect(img);
  std::filesystem::remove(model);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0].score, 230 / 255.f, 1e-4);
  EXPECT_NEAR(d[0].box.CenterX(), 20, 1e-3);
  EXPECT_NEAR(d[0].box.CenterY(), 30, 1e-3);
  EXPECT_NEAR(d[0].box.w, 10, 1e-3);
  EXPECT_NEAR(d[0].box.h, 20, 1e-3);
  EXPECT_NEAR(d[1].score, 153 / 255.f, 1e-4);
  EXPECT_NEAR(d[1].box.CenterX(), 50, 1e-3);
  EXPECT_NEAR(d[1].box.y, 35, 1e-3);
  EXPECT_EQ(d[1].cls, core::ObjectClass::kPerson);
}

INSTANTIATE_TEST_SUITE_P(Layouts, TinyYoloOnnx, ::testing::Values("v5", "v8"));

TEST(DetectorConfig, InputSizeIsOneSizeOrWidthAndHeight) {
  DetectorConfig c;
  LoadDetectorConfig(YAML::Load("{input_size: 384}"), "site.yaml: detector", &c);
  EXPECT_EQ(c.input_width, 384);
  EXPECT_EQ(c.input_height, 384);
  LoadDetectorConfig(YAML::Load("{input_size: [512, 288]}"), "site.yaml: detector", &c);
  EXPECT_EQ(c.input_width, 512);  // width first
  EXPECT_EQ(c.input_height, 288);
  try {
    LoadDetectorConfig(YAML::Load("{input_size: [512]}"), "site.yaml: detector", &c);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("site.yaml: detector.input_size"), std::string::npos)
        << e.what();
  }
  // The file setup converts for each size (models/manifest).
  const std::string dir = core::ModelDir();
  EXPECT_EQ(DefaultCenterNetPath(512, 512), dir + "/centernet.onnx");
  EXPECT_EQ(DefaultCenterNetPath(384, 384), dir + "/centernet-384.onnx");
  EXPECT_EQ(DefaultCenterNetPath(512, 384), dir + "/centernet-512x384.onnx");
  EXPECT_EQ(DefaultCenterNetPath(512, 288), dir + "/centernet-512x288.onnx");
  // A size setup does not convert: the error says which sizes exist and how to get another.
  DetectorConfig odd;
  odd.input_width = 640;
  odd.input_height = 480;
  try {
    Detector::Create(odd);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("640x480"), std::string::npos) << m;
    EXPECT_NE(m.find("[512, 384]"), std::string::npos) << m;
    EXPECT_NE(m.find("detector.model"), std::string::npos) << m;
  }
}

TEST(DetectorCreate, BadInputIsAClearError) {
  DetectorConfig c;
  c.model_path = "/nonexistent/centernet.onnx";
  try {
    Detector::Create(c);
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/centernet.onnx"), std::string::npos);
  }
  // A corrupt model file: garbage bytes.
  const std::string bad = std::filesystem::temp_directory_path() / "p2cws_corrupt.onnx";
  std::ofstream(bad) << "this is not an onnx model";
  c.model_path = bad;
  EXPECT_THROW(Detector::Create(c), core::Error);
  std::filesystem::remove(bad);
  c.kind = "ssd";
  EXPECT_THROW(Detector::Create(c), core::Error);
  c.kind = "centernet";
  c.score_threshold = 1.5f;
  EXPECT_THROW(Detector::Create(c), core::Error);
}

}  // namespace
}  // namespace p2cws::detect
