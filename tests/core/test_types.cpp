#include <gtest/gtest.h>

#include <set>

#include "core/types.h"

namespace p2cws::core {
namespace {

TEST(BoxTest, IouHandComputed) {
  // Two 10x10 boxes overlapping in a 5x10 strip: inter 50, union 150.
  EXPECT_NEAR(Iou({0, 0, 10, 10}, {5, 0, 10, 10}), 50.f / 150.f, 1e-6);
  EXPECT_FLOAT_EQ(Iou({0, 0, 10, 10}, {20, 20, 5, 5}), 0.f);
  EXPECT_FLOAT_EQ(Iou({0, 0, 0, 10}, {0, 0, 0, 10}), 0.f);  // empty boxes
}

TEST(BoxTest, ClipBox) {
  const BoxTlwhPx c = ClipBox({-5, 90, 20, 20}, 100, 100);
  EXPECT_FLOAT_EQ(c.x, 0);
  EXPECT_FLOAT_EQ(c.w, 15);
  EXPECT_FLOAT_EQ(c.h, 10);
}

TEST(ClassTest, NamesRoundTrip) {
  for (int i = 0; i < kNumObjectClasses; ++i) {
    const auto c = static_cast<ObjectClass>(i);
    EXPECT_EQ(ObjectClassFromName(ObjectClassName(c)), c);
  }
  EXPECT_FALSE(ObjectClassFromName("giraffe").has_value());
  EXPECT_TRUE(IsVehicle(ObjectClass::kBus));
  EXPECT_FALSE(IsVehicle(ObjectClass::kCyclist));
}

TEST(PoseTopologyTest, PaperJointsAreDistinctBodyJoints) {
  EXPECT_STREQ(PoseLandmarkName(kLeftAnkle), "left_ankle");
  std::set<int> seen(kPaperJointToLandmark.begin(), kPaperJointToLandmark.end());
  EXPECT_EQ(seen.size(), static_cast<size_t>(kNumPaperJoints));
  // PCNC column order (docs/INTENTION.md): right arm, left arm, right leg, left leg, eyes.
  EXPECT_STREQ(PaperJointName(0), "right_shoulder");
  EXPECT_STREQ(PaperJointName(2), "right_wrist");
  EXPECT_STREQ(PaperJointName(3), "left_shoulder");
  EXPECT_STREQ(PaperJointName(8), "right_ankle");
  EXPECT_STREQ(PaperJointName(11), "left_ankle");
  EXPECT_STREQ(PaperJointName(12), "right_eye");
  EXPECT_STREQ(PaperJointName(13), "left_eye");
}

}  // namespace
}  // namespace p2cws::core
