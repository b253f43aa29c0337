// The `metric` feature mode and the per-track helpers, on hand-computed geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "features/metric_features.h"
#include "features/pose_features.h"
#include "orientation/track_orientation.h"

namespace p2cws::features {
using namespace p2cws::orientation;  // NOLINT(google-build-using-namespace)
namespace {

// 2000 x 1000 px image; the ground plane is 1 m per 100 px, x east = u / 100, y north =
// -v / 100 (an orthographic top view, so metres are easy to check by hand).
site::Site GroundSite() {
  site::Site s;
  s.width_px = 2000;
  s.height_px = 1000;
  std::vector<site::GroundPlane::Pair> pairs = {
      {{0, 0}, {0, 0}}, {{1000, 0}, {10, 0}}, {{1000, 1000}, {10, -10}}, {{0, 1000}, {0, -10}}};
  s.ground = site::FitGroundPlane(pairs, "test");
  site::Crosswalk cw;
  cw.id = "cw";
  cw.entrances.push_back({{500, 400}, {700, 400}});  // midpoint (600, 400) -> (6, -4) m
  s.crosswalks.push_back(cw);
  site::Road road{"road", {{0, 500}, {2000, 500}, {2000, 1000}, {0, 1000}}, {}};
  s.roads.push_back(road);
  s.regions.push_back({"road", 6, road.polygon_px});
  s.label_map = site::RenderLabelMap(s);
  return s;
}

TEST(MetricFeatures, KnowledgeBaseDistanceEq5) {
  // 1/2 (1.7 / 100 + 1.5 / 200) * |(300, 400)| = 0.5 * 0.0245 * 500 = 6.125 m.
  EXPECT_DOUBLE_EQ(KnowledgeBaseDistanceM({0, 0}, 100, 1.7, {300, 400}, 200, 1.5), 6.125);
}

TEST(MetricFeatures, SpeedNeedsHalfASecondThenIsMetric) {
  const site::Site site = GroundSite();
  MetricExtractor ex(site);
  std::vector<MetricResult> out;
  // Foot point moves 10 px per 0.1 s = 1 m/s east.
  for (int k = 0; k <= 6; ++k) {
    MetricFrame f;
    f.frame = k;
    f.t_us = k * 100000;
    f.pedestrians = {{1, {100.f + 10 * k - 20, 300 - 100, 40, 100}, nullptr}};
    ex.Process(f, &out);
    if (k < 5) {
      EXPECT_EQ(out[0].m.speed_mps, 0.f) << "before 0.5 s of history, k = " << k;
    } else {
      EXPECT_NEAR(out[0].m.speed_mps, 1.0, 1e-5) << k;
      EXPECT_NEAR(out[0].velocity.x, 1.0, 1e-6);
    }
  }
  // Foot (160, 300) -> (1.6, -3) m; entrance midpoint (6, -4): sqrt(4.4^2 + 1) m.
  ASSERT_TRUE(out[0].m.crosswalk_distance_m.has_value());
  EXPECT_NEAR(*out[0].m.crosswalk_distance_m, std::hypot(4.4, 1.0), 1e-4);
  // No pose: body = motion direction (east); entrance line p1 - p2 = (-2, 0) m: cos = -1.
  ASSERT_TRUE(out[0].m.crosswalk_cos.has_value());
  EXPECT_NEAR(*out[0].m.crosswalk_cos, -1.0, 1e-6);
  EXPECT_FALSE(out[0].in_road);  // foot at v = 300, the road starts at v = 500
  EXPECT_EQ(out[0].m.location_class, 11);
}

TEST(MetricFeatures, ClosestApproachingVehicleOnly) {
  const site::Site site = GroundSite();
  MetricExtractor ex(site);
  std::vector<MetricResult> out;
  // Pedestrian standing with the foot at (1000, 600) = (10, -6) m. Vehicle 7 drives east
  // towards it at 10 m/s (100 px per 0.1 s); vehicle 8, nearer, drives away west at 10 m/s;
  // vehicle 9 is parked next to the pedestrian.
  for (int k = 0; k <= 5; ++k) {
    MetricFrame f;
    f.frame = k;
    f.t_us = k * 100000;
    f.pedestrians = {{1, {980, 500, 40, 100}, nullptr}};
    f.vehicles = {{7, core::ObjectClass::kCar, {100.f + 100 * k, 500, 200, 100}},
                  {8, core::ObjectClass::kCar, {1100.f + 100 * k, 500, 200, 100}},
                  {9, core::ObjectClass::kCar, {1050, 500, 200, 100}}};
    ex.Process(f, &out);
  }
  ASSERT_EQ(out[0].vehicle_id, 7);
  // Vehicle 7 at k = 5: box x 600..800, front (moving right) = bottom-right (800, 600) ->
  // (8, -6) m: 2 m from the pedestrian.
  EXPECT_NEAR(*out[0].m.vehicle_distance_m, 2.0, 1e-4);
  EXPECT_NEAR(out[0].m.vehicle_speed_mps, 10.0, 1e-3);
  EXPECT_TRUE(out[0].in_road);
  EXPECT_EQ(out[0].m.crossing, 1);
  EXPECT_EQ(out[0].m.location_class, 6);
}

TEST(TrackFeatures, MotionAngleConvention) {
  EXPECT_NEAR(*MotionPaperAngleDeg(-1, 0), 0.0, 1e-9);   // image-left
  EXPECT_NEAR(*MotionPaperAngleDeg(0, -1), 90.0, 1e-9);  // up the image: away
  EXPECT_NEAR(*MotionPaperAngleDeg(1, 0), 180.0, 1e-9);  // image-right
  EXPECT_NEAR(*MotionPaperAngleDeg(0, 1), 270.0, 1e-9);  // towards the camera
  EXPECT_FALSE(MotionPaperAngleDeg(0, 0).has_value());
}

TEST(TrackFeatures, CircularSmoothingWrapsAndFollows) {
  OrientationTrackConfig c;
  c.tau_s = 1.0;
  OrientationTracker t(c);
  // 350 then 10 degrees: the circular mean goes through 0, never through 180.
  auto o = t.Update(1, 0, 350.0, std::nullopt, 0, 0, 100);
  EXPECT_NEAR(*o.body_deg, 350.0, 1e-9);
  EXPECT_FALSE(o.head_deg.has_value());
  o = t.Update(1, 1000000, 10.0, std::nullopt, 0, 0, 100);
  // a = 1 - e^-1 = 0.632: the blend of the unit vectors of 350 and 10 lands at ~2.6 degrees.
  const double a = 1 - std::exp(-1.0);
  const double x = std::cos(-10 * M_PI / 180) * (1 - a) + std::cos(10 * M_PI / 180) * a;
  const double y = std::sin(-10 * M_PI / 180) * (1 - a) + std::sin(10 * M_PI / 180) * a;
  EXPECT_NEAR(*o.body_deg, std::atan2(y, x) * 180 / M_PI, 1e-9);
  // A frame without a pose keeps the value.
  o = t.Update(1, 1100000, std::nullopt, std::nullopt, 0, 0, 100);
  EXPECT_NEAR(*o.body_deg, std::atan2(y, x) * 180 / M_PI, 1e-9);
}

TEST(TrackFeatures, MotionFusionWhenMoving) {
  OrientationTrackConfig c;
  c.tau_s = 0;  // no smoothing: see the fusion alone
  c.motion_weight = 0.5;
  OrientationTracker t(c);
  // Pose says 90 (away), the track moves right fast (180): half-way is 135.
  auto o = t.Update(1, 0, 90.0, std::nullopt, 100, 0, 100);
  EXPECT_NEAR(*o.body_deg, 135.0, 1e-9);
  // Standing still (0.1 heights/s < 0.3): the pose alone.
  o = t.Update(1, 100000, 90.0, std::nullopt, 10, 0, 100);
  EXPECT_NEAR(*o.body_deg, 90.0, 1e-9);
}

TEST(TrackFeatures, PoseMappingHipCentredToPcncFrame) {
  core::Pose3D pose;
  for (auto& w : pose.world) w = {0.1f, 0.2f, 0.3f};
  pose.world[core::kLeftHip] = {0.1f, 0.0f, 0.0f};
  pose.world[core::kRightHip] = {-0.1f, 0.0f, 0.0f};
  pose.world[core::kRightShoulder] = {-0.2f, -0.5f, 0.05f};  // paper joint 0
  features::FeatureValues v{};
  PoseMapping m;
  m.offset_m = {0.0, -0.14, 0.02};
  m.scale = 0.5;
  PoseFeatureValues(pose, m, &v);
  EXPECT_NEAR(v[0], 0.5 * -0.2 + 0.0, 1e-7);
  EXPECT_NEAR(v[1], 0.5 * -0.5 - 0.14, 1e-7);
  EXPECT_NEAR(v[2], 0.5 * 0.05 + 0.02, 1e-7);
  // Paper joint 6 is the right hip: (-0.1, 0, 0) -> (-0.05, -0.14, 0.02).
  EXPECT_NEAR(v[18], -0.05, 1e-7);
  EXPECT_NEAR(v[19], -0.14, 1e-7);
}

}  // namespace
}  // namespace p2cws::features
