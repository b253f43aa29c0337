// BlazePose stage: ROI geometry by hand, and the real model on real pedestrians.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "pose/pose_estimator.h"

namespace p2cws::pose {
namespace {

TEST(Roi, SquareAroundBoxWithMargin) {
  const SquareRoi r = RoiFromBox({100, 50, 40, 80}, 1.25f);
  EXPECT_FLOAT_EQ(r.cx, 120);
  EXPECT_FLOAT_EQ(r.cy, 90);
  EXPECT_FLOAT_EQ(r.side, 100);
}

TEST(Roi, CropMapsPixelsAndPadsOutside) {
  // A white 10x10 square at (200..209, 100..109) in a black frame.
  cv::Mat img(300, 400, CV_8UC3, cv::Scalar(0, 0, 0));
  img(cv::Rect(200, 100, 10, 10)).setTo(cv::Scalar(255, 255, 255));
  // ROI centred on the square's centre, side 40 -> 4x magnification in a 160 crop.
  cv::Mat crop = CropSquare(img, {205, 105, 40}, 160);
  ASSERT_EQ(crop.rows, 160);
  EXPECT_EQ(crop.at<cv::Vec3b>(80, 80)[0], 255);  // centre of the square
  EXPECT_EQ(crop.at<cv::Vec3b>(5, 5)[0], 0);
  // Square spans crop pixels (200-185)*4 = 60 .. 100.
  EXPECT_EQ(crop.at<cv::Vec3b>(80, 62)[0], 255);
  EXPECT_EQ(crop.at<cv::Vec3b>(80, 56)[0], 0);
  // ROI hanging over the top-left corner: outside is zero, inside is the image.
  cv::Mat corner = CropSquare(img, {0, 0, 100}, 100);
  EXPECT_EQ(corner.at<cv::Vec3b>(10, 10), cv::Vec3b(0, 0, 0));
}

TEST(PoseCreate, BadConfigAndMissingModel) {
  PoseConfig c;
  c.variant = "huge";
  EXPECT_THROW(PoseEstimator::Create(c), core::Error);
  c.variant = "lite";
  c.model_path = "/nonexistent/blazepose.onnx";
  try {
    PoseEstimator::Create(c);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/blazepose.onnx"), std::string::npos);
  }
}

// The pedestrians of pose_example.png (hand-drawn boxes, see tests/detect/test_real.cpp).
struct Person {
  core::BoxTlwhPx box;
  bool head_in_frame;
};
const Person kPeople[] = {{{598, 32, 24, 70}, true},
                          {{624, 0, 19, 42}, false},
                          {{643, 0, 18, 42}, false},
                          {{741, 39, 34, 70}, true}};

class PoseReal : public ::testing::TestWithParam<const char*> {};

TEST_P(PoseReal, SkeletonLiesOnEachPedestrian) {
  const std::string path = testing::SharedData("cctv/pose_example.png");
  P2CWS_REQUIRE_SHARED(path);
  PoseConfig c;
  c.variant = GetParam();
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-" + c.variant + ".onnx"));
  auto est = PoseEstimator::Create(c);
  // The two people cut by the top edge have no head in the image: BlazePose's pose flag
  // (a whole-person confidence) is unreliable for them, so their landmarks are checked with
  // the flag threshold off.
  PoseConfig c_truncated = c;
  c_truncated.min_pose_score = 0;
  auto est_truncated = PoseEstimator::Create(c_truncated);
  cv::Mat img = cv::imread(path);
  for (const auto& person : kPeople) {
    const auto& b = person.box;
    auto pose = (person.head_in_frame ? est : est_truncated)->Estimate(img, b);
    ASSERT_TRUE(pose.has_value()) << "no pose for the person at " << b.x << "," << b.y;
    const auto& L = pose->image;
    using namespace core;
    // Feet below hips below shoulders (image v grows downwards).
    for (int ankle : {kLeftAnkle, kRightAnkle}) {
      EXPECT_GT(L[ankle].v_px, L[kLeftHip].v_px) << b.x;
      EXPECT_GT(L[ankle].v_px, L[kRightHip].v_px) << b.x;
    }
    // Hips and ankles inside the box (2 px tolerance for the hand-drawn box).
    for (int k : {kLeftHip, kRightHip, kLeftAnkle, kRightAnkle, kLeftKnee, kRightKnee}) {
      EXPECT_GE(L[k].u_px, b.x - 2) << PoseLandmarkName(k) << " at " << b.x;
      EXPECT_LE(L[k].u_px, b.Right() + 2) << PoseLandmarkName(k) << " at " << b.x;
      EXPECT_GE(L[k].v_px, b.y - 2) << PoseLandmarkName(k) << " at " << b.x;
      EXPECT_LE(L[k].v_px, b.Bottom() + 2) << PoseLandmarkName(k) << " at " << b.x;
    }
    if (person.head_in_frame) {
      EXPECT_LT(L[kNose].v_px, L[kLeftShoulder].v_px);
      EXPECT_LT(L[kLeftShoulder].v_px, L[kLeftHip].v_px);
      // World landmarks: metres, y down, hip-centred; a standing adult's eyes to ankles is
      // about 1.4-1.7 m, and the pelvis is near the origin.
      const float height = pose->world[kLeftAnkle].y_m - pose->world[kLeftEye].y_m;
      EXPECT_GT(height, 1.0f);
      EXPECT_LT(height, 2.0f);
      const auto& hip = pose->world[kLeftHip];
      EXPECT_LT(std::abs(hip.y_m), 0.15f);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, PoseReal, ::testing::Values("lite", "full", "heavy"));

// backend auto = the manifest's default (xnnpack); the batched entry point is Estimate per box;
// both backends agree on the landmarks.
TEST(PoseBackends, BatchEqualsSingleAndBackendsAgree) {
  const std::string path = testing::SharedData("cctv/pose_example.png");
  P2CWS_REQUIRE_SHARED(path);
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-lite.onnx"));
  PoseConfig c;
  c.variant = "lite";
  c.min_pose_score = 0;
  auto xnn = PoseEstimator::Create(c);
  EXPECT_EQ(xnn->BackendName(), "xnnpack");
  c.backend = "opencv";
  auto ocv = PoseEstimator::Create(c);
  EXPECT_EQ(ocv->BackendName(), "opencv");
  const cv::Mat img = cv::imread(path);
  std::vector<core::BoxTlwhPx> boxes;
  for (const auto& p : kPeople) boxes.push_back(p.box);
  const auto batch = xnn->EstimateBatch(img, boxes);
  ASSERT_EQ(batch.size(), boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    const auto one = xnn->Estimate(img, boxes[i]);
    const auto ref = ocv->Estimate(img, boxes[i]);
    ASSERT_TRUE(one && batch[i] && ref);
    EXPECT_EQ(batch[i]->pose_score, one->pose_score);
    for (int k = 0; k < core::kNumPoseLandmarks; ++k) {
      EXPECT_EQ(batch[i]->image[k].u_px, one->image[k].u_px);
      EXPECT_NEAR(one->image[k].u_px, ref->image[k].u_px, 0.01) << i << " " << k;
      EXPECT_NEAR(one->image[k].v_px, ref->image[k].v_px, 0.01) << i << " " << k;
      EXPECT_NEAR(one->world[k].z_m, ref->world[k].z_m, 1e-4) << i << " " << k;
    }
  }
  c.backend = "gpu";
  EXPECT_THROW(PoseEstimator::Create(c), core::Error);
}

}  // namespace
}  // namespace p2cws::pose
