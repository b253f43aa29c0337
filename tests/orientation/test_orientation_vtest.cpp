// The real orientation step (BlazePose full -> eq. (4) -> paper angle) on the hand-labelled
// pedestrians of vtest.avi (tests/fixtures/orientation, README there). Floors sit below the
// measured figures (docs/ORIENTATION.md) by a margin of about two people, so that a wrong axis,
// a mirrored angle or a broken crop fails while numeric noise between OpenCV builds does not.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "common/test_paths.h"
#include "core/paths.h"
#include "eval/orientation_dataset.h"
#include "eval/orientation_eval.h"
#include "orientation/orientation.h"
#include "pose/pose_estimator.h"

namespace p2cws::orientation {
using namespace p2cws::eval;  // NOLINT(google-build-using-namespace)
namespace {

std::string Fixture(const std::string& name) {
  return std::string(P2CWS_SOURCE_DIR) + "/tests/fixtures/orientation/" + name;
}

// Measured with BlazePose full (OpenCV 4.6, Debian 12): 28 people, 1 miss, Acc 22.5 57.1 %,
// Acc 45 82.1 %, MAE 25.3 deg. Floors: two more people wrong, MAE + 5 deg.
constexpr double kMinAcc45Pct = 75.0;
constexpr double kMinAcc22Pct = 50.0;
constexpr double kMaxMaeDeg = 30.0;

TEST(OrientationFixture, ListsAreLargeDisjointAndIn45DegreeSteps) {
  const auto scored = LoadOrientationList(Fixture("vtest_orientation.csv"));
  const auto calib = LoadOrientationList(Fixture("vtest_orientation_calib.csv"));
  EXPECT_GE(scored.size(), 20u);
  EXPECT_GE(calib.size(), 10u);
  std::set<std::string> keys;
  std::set<double> labels;
  for (const auto& s : scored) {
    EXPECT_TRUE(s.problem.empty()) << s.problem;
    EXPECT_EQ(std::fmod(s.truth_deg, 45.0), 0.0) << s.where;
    EXPECT_EQ(s.image_path, core::DemoVideo()) << s.where;
    keys.insert(SampleKey(s));
    labels.insert(s.truth_deg);
  }
  EXPECT_EQ(keys.size(), scored.size()) << "a person is listed twice";
  EXPECT_GE(labels.size(), 8u) << "every 45-degree direction should be represented";
  for (const auto& s : calib) {
    EXPECT_TRUE(s.problem.empty()) << s.problem;
    EXPECT_EQ(keys.count(SampleKey(s)), 0u) << SampleKey(s) << " is in both lists";
  }
}

TEST(OrientationFixture, RealPosesMeetTheFloors) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-full.onnx"));
  const auto samples = LoadOrientationList(Fixture("vtest_orientation.csv"));
  pose::PoseConfig pc;
  pc.variant = "full";
  auto pose = pose::PoseEstimator::Create(pc);
  SampleImages images(samples);
  std::vector<std::optional<double>> est;
  std::vector<double> truth;
  for (const auto& s : samples) {
    std::string err;
    const cv::Mat img = images.Get(s, &err);
    ASSERT_FALSE(img.empty()) << err;
    ASSERT_EQ(img.cols, 768);
    std::optional<double> angle;
    if (const auto p = pose->Estimate(img, s.box)) {
      if (const auto body = BodyOrientation(*p)) angle = PaperAngleDeg(body->direction_world);
    }
    est.push_back(angle);
    truth.push_back(s.truth_deg);
  }
  const OrientationScore score = ScoreOrientation(est, truth);
  EXPECT_EQ(score.people, static_cast<int>(samples.size()));
  EXPECT_LE(score.misses, 2);
  EXPECT_GE(score.accuracy_pct[1], kMinAcc45Pct);
  EXPECT_GE(score.accuracy_pct[0], kMinAcc22Pct);
  EXPECT_LE(score.mae_deg, kMaxMaeDeg);
  // The axis itself: people labelled towards the camera come out near 270, and profile views to
  // the left near 0 (a mirrored or rotated convention would put them 90-180 deg away).
  double towards = 0, left = 0;
  int n_towards = 0, n_left = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    if (!est[i]) continue;
    if (truth[i] == 270) towards += CircularErrorDeg(*est[i], 270), ++n_towards;
    if (truth[i] == 0) left += CircularErrorDeg(*est[i], 0), ++n_left;
  }
  ASSERT_GT(n_towards, 3);
  ASSERT_GT(n_left, 3);
  EXPECT_LT(towards / n_towards, 30.0);
  EXPECT_LT(left / n_left, 45.0);
}

}  // namespace
}  // namespace p2cws::orientation
