// The real detector (converted CenterNet) on real footage.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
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
    float best = 0;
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
TEST(CenterNetReal, FindsTheSevenPeopleAndTwoVehiclesOnVtestFrame200) {
  const std::string video = core::DemoVideo();
  P2CWS_REQUIRE_VIDEO(video);
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat frame;
  for (int i = 0; i <= 200; ++i) ASSERT_TRUE(cap.read(frame)) << "frame " << i;
  auto dets = MakeCenterNet()->Detect(frame);
  int persons = 0, confident_persons = 0, vehicles = 0;
  for (const auto& d : dets) {
    persons += d.cls == core::ObjectClass::kPerson;
    confident_persons += d.cls == core::ObjectClass::kPerson && d.score >= 0.5f;
    vehicles += core::IsVehicle(d.cls);
  }
  auto best_iou = [&](const core::BoxTlwhPx& gt, bool vehicle) {
    float best = 0;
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

TEST(CenterNetReal, EmptyAndPeoplelessImages) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto det = MakeCenterNet();
  EXPECT_TRUE(det->Detect(cv::Mat()).empty());
  cv::Mat grey(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  EXPECT_TRUE(det->Detect(grey).empty());
}

}  // namespace
}  // namespace p2cws::detect
