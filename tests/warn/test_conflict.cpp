// Conflict geometry, PET and levels (warn/conflict.h) against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>

#include "warn/conflict.h"

namespace p2cws::warn {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Footprint, DistanceToARotatedRectangle) {
  // 4 m x 2 m, centred at (2, 1), heading 30 deg.
  const cv::Point2d h(std::cos(kPi / 6), std::sin(kPi / 6)), n(-h.y, h.x);
  const Footprint f{{2, 1}, h, 4, 2};
  EXPECT_NEAR(DistancePointFootprint(f.center_m + 3 * h, f), 1, 1e-12);  // 1 m past the front
  EXPECT_NEAR(DistancePointFootprint(f.center_m - 3 * h, f), 1, 1e-12);  // behind the rear
  EXPECT_NEAR(DistancePointFootprint(f.center_m + 2 * n, f), 1, 1e-12);  // 1 m left of it
  EXPECT_NEAR(DistancePointFootprint(f.center_m + 3 * h + 2 * n, f), std::sqrt(2.0), 1e-12);
  EXPECT_EQ(DistancePointFootprint(f.center_m + 1.9 * h - 0.9 * n, f), 0);  // inside
  // The same point in world axes is 3 m east of the centre: without the rotation it would be
  // 1 m from the front; rotated by 30 deg it is u = 2.598, w = -1.5 -> (0.598, 0.5).
  EXPECT_NEAR(DistancePointFootprint({5, 1}, f), std::hypot(3 * h.x - 2, 0.5), 1e-12);
}

TEST(Footprint, DiskGap) {
  const Footprint f{{0, 0}, {0, 1}, 4.5, 1.8};                   // heading north
  EXPECT_NEAR(GapDiskFootprint({0, 3.25}, 0.3, f), 0.7, 1e-12);  // 1 m ahead of the front
  EXPECT_NEAR(GapDiskFootprint({1.9, 0}, 0.3, f), 0.7, 1e-12);   // beside
  EXPECT_EQ(GapDiskFootprint({1.1, 0}, 0.3, f), 0);              // touching: 0.2 < 0.3
}

Trajectory Vehicle(cv::Point2d p, cv::Point2d heading, double v, double a) {
  VehicleMotion m;
  m.position_m = p;
  m.heading = heading;
  m.speed_mps = v;
  m.accel_mps2 = a;
  return PredictVehicle(m, EngineConfig{});
}

TEST(AssessPair, CollisionCourseConflictTimeIsTheFirstSampleBelowSep) {
  const EngineConfig c;
  // Car east at 10 m/s, front at x = -20; pedestrian standing at (0, 0) in its path. The gap
  // (front to disk) is 20 - 0.3 - 10 t: below 0.5 m after 1.92 s, first sample t = 1.95 s.
  const Trajectory car = Vehicle({-22.25, 0}, {1, 0}, 10, 0);
  const Trajectory ped = PredictPedestrian({0, 0}, {0, 0}, c);
  const PairAssessment a = AssessPair(ped, car, 4.5, 1.8, c);
  EXPECT_TRUE(a.conflict);
  EXPECT_TRUE(a.hold);
  ASSERT_TRUE(a.has_candidate);
  EXPECT_NEAR(a.conflict_time_s, 1.95, 1e-9);
  EXPECT_EQ(a.min_distance_m, 0);
  EXPECT_NEAR(a.conflict_point_m.x, 0, 1e-12);
  EXPECT_NEAR(a.vehicle_at_conflict_m.x, -22.25 + 19.5, 1e-9);
}

TEST(AssessPair, PostEncroachmentTimeWhenThePedestrianPassesFirst) {
  const EngineConfig c;
  // Car east at 10 m/s along y = 0, centre at x = -30. Pedestrian north along x = 0 at 1.5 m/s.
  // The car (inflated by the 0.3 m disk) covers (0, y) for |y| <= 0.9 once its front is at
  // x = -0.3 (t = 2.745 s); at the rounded corner y = 1.2 only when the front is at x = 0
  // (t = 2.775 s). The pedestrian passes y = 1.2 at t_l = 2.145 s: PET = 2.775 - 2.145 = 0.63 s,
  // the smallest gap along its path (at y = 0.9 it is 2.745 - 1.945 = 0.8 s).
  const Trajectory car = Vehicle({-30, 0}, {1, 0}, 10, 0);
  const Trajectory ped = PredictPedestrian({0, 1.2 - 1.5 * 2.145}, {0, 1.5}, c);
  const PairAssessment a = AssessPair(ped, car, 4.5, 1.8, c);
  // Both trajectories are sampled every 0.05 s: the pedestrian's last sample in the band can be
  // up to one step early and the car's first covering sample up to one step late, so the
  // sampled PET is the true one plus [0, 0.1] s (here 0.70: pedestrian at 2.10 s, car at 2.80 s).
  ASSERT_TRUE(a.pet_s.has_value());
  EXPECT_GE(*a.pet_s, 0.63 - 1e-9);
  EXPECT_LE(*a.pet_s, 0.63 + 0.1 + 1e-9);
  EXPECT_GT(a.min_distance_m, c.sep_m);                // never close at the same time ...
  EXPECT_TRUE(a.conflict);                             // ... but PET < 1 s
  EXPECT_NEAR(a.conflict_time_s, 2.775, 0.05 + 1e-9);  // the car at the PET point, one step
  // 1.4 s later for the car: PET 2.03 s > pet_clear (sampled 2.10 s, beyond the 2.05 s search
  // window): no PET, no conflict, not even held.
  const Trajectory late = Vehicle({-44, 0}, {1, 0}, 10, 0);
  const PairAssessment b = AssessPair(ped, late, 4.5, 1.8, c);
  EXPECT_FALSE(b.pet_s.has_value());
  // 1.3 s later: PET 1.93 s (sampled within [1.93, 2.03]), held but not a conflict.
  const PairAssessment b2 = AssessPair(ped, Vehicle({-43, 0}, {1, 0}, 10, 0), 4.5, 1.8, c);
  ASSERT_TRUE(b2.pet_s.has_value());
  EXPECT_GE(*b2.pet_s, 1.93 - 1e-9);
  EXPECT_LE(*b2.pet_s, 1.93 + 0.1 + 1e-9);
  EXPECT_FALSE(b2.conflict);
  EXPECT_FALSE(b.conflict);
  EXPECT_FALSE(b.hold);
  // 0.8 s later: PET 1.43 s, between pet_serious and pet_clear: held but not a new conflict.
  const Trajectory mid = Vehicle({-38, 0}, {1, 0}, 10, 0);
  const PairAssessment m = AssessPair(ped, mid, 4.5, 1.8, c);
  EXPECT_FALSE(m.conflict);
  EXPECT_TRUE(m.hold);
}

TEST(AssessPair, BrakingVehicleThatStopsAMetreShortIsNoConflict) {
  const EngineConfig c;
  const Trajectory ped = PredictPedestrian({0, 0}, {0, 0}, c);
  // 10 m/s braking at 5 m/s^2: 10 m to stop. Front from x = -11 stops at x = -1.0: the gap to
  // the disk is 0.7 m, more than sep (0.5) but less than the 1 m stop margin: conflict.
  const PairAssessment near = AssessPair(ped, Vehicle({-13.25, 0}, {1, 0}, 10, -5), 4.5, 1.8, c);
  EXPECT_NEAR(near.min_distance_m, 0.7, 1e-9);
  EXPECT_TRUE(near.conflict);
  EXPECT_NEAR(near.conflict_time_s, 2.0, 1e-9);  // at rest after v / a = 2 s
  // Stopping at x = -1.6 (gap 1.3 m): no conflict.
  const PairAssessment far = AssessPair(ped, Vehicle({-13.85, 0}, {1, 0}, 10, -5), 4.5, 1.8, c);
  EXPECT_NEAR(far.min_distance_m, 1.3, 1e-9);
  EXPECT_FALSE(far.conflict);
  EXPECT_FALSE(far.hold);
  // Without braking it would be a collision.
  EXPECT_TRUE(AssessPair(ped, Vehicle({-13.85, 0}, {1, 0}, 10, 0), 4.5, 1.8, c).conflict);
}

TEST(AssessPair, RotatedFootprintMatters) {
  const EngineConfig c;
  // A car heading north-east passes a pedestrian standing 2 m left of its centre line: with the
  // footprint along the heading the closest gap is 2 - 0.9 (half width) - 0.3 (disk) = 0.8 m,
  // no conflict. An unrotated 4.5 x 1.8 box at the same centre (origin, reached at t = 2.5 s)
  // would be 1.414 - 0.9 - 0.3 = 0.21 m from the disk at (-1.414, 1.414): a false conflict.
  const cv::Point2d h(std::sqrt(0.5), std::sqrt(0.5)), n(-h.y, h.x);
  const Trajectory car = Vehicle(cv::Point2d(0, 0) - 20 * h, h, 8, 0);
  const Trajectory ped = PredictPedestrian(2.0 * n, {0, 0}, c);
  const PairAssessment a = AssessPair(ped, car, 4.5, 1.8, c);
  EXPECT_NEAR(a.min_distance_m, 0.8, 1e-9);
  EXPECT_FALSE(a.conflict);
}

TEST(Levels, ThresholdsOfTheIssue) {
  const EngineConfig c;
  const double v = 50 / 3.6;
  // T_warn = 1.5 + 13.889 / 6.8 + 0.3 = 3.8425 s; T_imm = 1.2 + 13.889 / 8 = 2.9361 s.
  EXPECT_NEAR(WarningTimeS(c, v), 3.84248, 1e-5);
  EXPECT_NEAR(ImminentTimeS(c, v), 2.93611, 1e-5);
  EXPECT_EQ(LevelFor(6.01, v, c), Level::kNone);
  EXPECT_EQ(LevelFor(6.0, v, c), Level::kAdvisory);
  EXPECT_EQ(LevelFor(3.85, v, c), Level::kAdvisory);
  EXPECT_EQ(LevelFor(3.84, v, c), Level::kWarning);
  EXPECT_EQ(LevelFor(2.94, v, c), Level::kWarning);
  EXPECT_EQ(LevelFor(2.93, v, c), Level::kImminent);
  EXPECT_EQ(LevelFor(0, v, c), Level::kImminent);
  // 20 km/h: T_warn 2.617 s, T_imm 1.894 s.
  EXPECT_EQ(LevelFor(2.62, 20 / 3.6, c), Level::kAdvisory);
  EXPECT_EQ(LevelFor(2.61, 20 / 3.6, c), Level::kWarning);
  EXPECT_EQ(LevelFor(1.89, 20 / 3.6, c), Level::kImminent);
}

}  // namespace
}  // namespace p2cws::warn
