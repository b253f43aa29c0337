// The real detector (converted CenterNet) on real footage.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "detect/detector.h"

namespace p2cws::detect {
namespace {

// The four pedestrians on the pavements of pose_example.png, boxes drawn by hand (x, y, w, h).
// The two at the top are cut by the frame edge (heads outside the image).
const core::BoxTlwhPx kPoseExamplePeople[] = {
    {598, 32, 24, 70}, {624, 0, 19, 42}, {643, 0, 18, 42}, {741, 39, 34, 70}};

std::unique_ptr<Detector> MakeCenterNet() {
  DetectorConfig c;  // defaults: the shipped CenterNet at its native 512x512
  return Detector::Create(c);
}

TEST(CenterNetReal, FindsAllFourPedestriansOnPoseExample) {
  const std::string image_path = testing::SharedData("cctv/pose_example.png");
  P2CWS_REQUIRE_SHARED(image_path);
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  cv::Mat image = cv::imread(image_path);
  ASSERT_FALSE(image.empty());
  auto dets = MakeCenterNet()->Detect(image);
  int persons = 0;
  for (const auto& d : dets) persons += d.cls == core::ObjectClass::kPerson;
  for (const auto& gt : kPoseExamplePeople) {
    double best = 0;
    for (const auto& d : dets) {
      if (d.cls == core::ObjectClass::kPerson) best = std::max(best, core::Iou(d.box, gt));
    }
    EXPECT_GE(best, 0.5f) << "no person detection on the pedestrian at " << gt.x << "," << gt.y;
  }
  // Nothing else in the scene is a person; allow one partial (legs-only) duplicate.
  EXPECT_LE(persons, 5);
  // The crossing is empty: no vehicle anywhere in the frame.
  int vehicles = 0;
  for (const auto& d : dets) vehicles += core::IsVehicle(d.cls);
  EXPECT_EQ(vehicles, 0);
}

// vtest.avi frame 200, boxes drawn by hand (x, y, w, h): the seven people in view, and the two
// parked vehicles at the top right (the white van, the light-blue car cut by the right edge).
const core::BoxTlwhPx kVtest200People[] = {
    {83, 153, 27, 62},  {220, 190, 30, 77},  {487, 143, 31, 77}, {677, 99, 21, 55},
    {703, 103, 18, 52}, {617, 263, 33, 105}, {705, 253, 38, 100}};
const core::BoxTlwhPx kVtest200Vehicles[] = {{652, 43, 72, 53}, {733, 50, 35, 42}};

// Both ways: every person and vehicle is found, and little else. At the default 0.3 threshold
// two weak false persons (a sign post and a stone, scores ~0.3) are allowed; above 0.5 only the
// seven people remain (they score 0.55-0.65). The van is reported as car and as truck (NMS is
// per class), so three vehicle boxes at most.
void ExpectTheSevenPeopleAndTwoVehiclesOnVtestFrame200(const DetectorConfig& config) {
  cv::VideoCapture cap(core::DemoVideo());
  ASSERT_TRUE(cap.isOpened());
  cv::Mat frame;
  for (int i = 0; i <= 200; ++i) ASSERT_TRUE(cap.read(frame)) << "frame " << i;
  auto dets = Detector::Create(config)->Detect(frame);
  int persons = 0, confident_persons = 0, vehicles = 0;
  for (const auto& d : dets) {
    persons += d.cls == core::ObjectClass::kPerson;
    confident_persons += d.cls == core::ObjectClass::kPerson && d.score >= 0.5f;
    vehicles += core::IsVehicle(d.cls);
  }
  auto best_iou = [&](const core::BoxTlwhPx& gt, bool vehicle) {
    double best = 0;
    for (const auto& d : dets) {
      if (vehicle ? core::IsVehicle(d.cls) : d.cls == core::ObjectClass::kPerson) {
        best = std::max(best, core::Iou(d.box, gt));
      }
    }
    return best;
  };
  for (const auto& gt : kVtest200People) {
    EXPECT_GE(best_iou(gt, false), 0.5f) << "no person detection at " << gt.x << "," << gt.y;
  }
  for (const auto& gt : kVtest200Vehicles) {
    EXPECT_GE(best_iou(gt, true), 0.5f) << "no vehicle detection at " << gt.x << "," << gt.y;
  }
  EXPECT_EQ(confident_persons, 7);
  EXPECT_GE(persons, 7);
  EXPECT_LE(persons, 9);
  EXPECT_GE(vehicles, 2);
  EXPECT_LE(vehicles, 3);
}

TEST(CenterNetReal, FindsTheSevenPeopleAndTwoVehiclesOnVtestFrame200) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  ExpectTheSevenPeopleAndTwoVehiclesOnVtestFrame200(DetectorConfig());
}

// The aspect-matched 512x384 conversion (4:3, vtest's 768x576: the 512 model's horizontal
// resolution, nothing stretched) loaded by its size alone, with no model path: the same people
// and vehicles.
TEST(CenterNetReal, AspectMatched512x384FindsTheSameOnVtestFrame200) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet-512x384.onnx"));
  DetectorConfig c;
  c.input_width = 512;
  c.input_height = 384;
  ExpectTheSevenPeopleAndTwoVehiclesOnVtestFrame200(c);
}

TEST(CenterNetReal, EmptyAndPeoplelessImages) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto det = MakeCenterNet();
  EXPECT_TRUE(det->Detect(cv::Mat()).empty());
  cv::Mat grey(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  EXPECT_TRUE(det->Detect(grey).empty());
}

cv::Mat VtestFrame200() {
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat frame;
  for (int i = 0; i <= 200; ++i) {
    if (!cap.read(frame)) return {};
  }
  return frame;
}

// The same detections from the XNNPACK backend as from OpenCV DNN (the reference backend):
// outputs agree to ~1e-5 relative (tests/models), so boxes to a fraction of a pixel.
TEST(CenterNetReal, BothBackendsGiveTheSameDetections) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const cv::Mat frame = VtestFrame200();
  if (frame.empty()) GTEST_SKIP() << "demo video missing: " << core::DemoVideo();
  DetectorConfig c;
  c.backend = "xnnpack";
  const auto a = Detector::Create(c)->Detect(frame);
  c.backend = "opencv";
  const auto b = Detector::Create(c)->Detect(frame);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 6u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].cls, b[i].cls) << i;
    EXPECT_NEAR(a[i].score, b[i].score, 1e-4) << i;
    EXPECT_NEAR(a[i].box.x, b[i].box.x, 0.05) << i;
    EXPECT_NEAR(a[i].box.y, b[i].box.y, 0.05) << i;
    EXPECT_NEAR(a[i].box.w, b[i].box.w, 0.05) << i;
    EXPECT_NEAR(a[i].box.h, b[i].box.h, 0.05) << i;
  }
}

// Letterboxing maps boxes back correctly: the 768x576 frame letterboxed into 512x512 is (up to
// interpolation at the frame's top and bottom rows) the 768x768 image with the frame pasted at
// y = 96, stretched. So the letterbox detections on the frame are the stretch detections on that
// image moved up by 96 px; a wrong offset or scale is off by tens of pixels.
TEST(CenterNetReal, LetterboxMapsBoxesBackToTheFrame) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const cv::Mat frame = VtestFrame200();
  if (frame.empty()) GTEST_SKIP() << "demo video missing: " << core::DemoVideo();
  cv::Mat square(768, 768, CV_8UC3, cv::Scalar::all(0));
  frame.copyTo(square(cv::Rect(0, 96, 768, 576)));
  DetectorConfig c;
  const auto stretched = Detector::Create(c)->Detect(square);
  c.resize = "letterbox";
  const auto boxed = Detector::Create(c)->Detect(frame);
  int persons = 0;
  for (const auto& d : boxed) {
    if (d.cls != core::ObjectClass::kPerson) continue;
    ++persons;
    core::BoxTlwhPx moved = d.box;
    moved.y += 96;
    double best = 0;
    for (const auto& s : stretched) best = std::max(best, core::Iou(s.box, moved));
    EXPECT_GT(best, 0.9f) << "letterbox person at " << d.box.x << "," << d.box.y;
  }
  EXPECT_GE(persons, 6);
}

TEST(CenterNetConfig, BackendAndResizeAreChecked) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  DetectorConfig c;
  c.backend = "cuda";
  EXPECT_THROW(Detector::Create(c), core::Error);
  c.backend = "auto";
  c.resize = "crop";
  EXPECT_THROW(Detector::Create(c), core::Error);
  c.resize = "stretch";
  c.input_width = c.input_height = 384;
  c.model_path = testing::Model("centernet.onnx");  // the 512 file with a 384 config
  try {
    Detector::Create(c);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("input_size"), std::string::npos) << e.what();
  }
  // Without a model path, a 384 / 320 input loads the conversion for that size.
  for (int size : {384, 320}) {
    const std::string file = testing::Model("centernet-" + std::to_string(size) + ".onnx");
    P2CWS_REQUIRE_MODEL(file);
    c.model_path.clear();
    c.input_width = c.input_height = size;
    EXPECT_NO_THROW(Detector::Create(c)) << size;
  }
}

}  // namespace
}  // namespace p2cws::detect
