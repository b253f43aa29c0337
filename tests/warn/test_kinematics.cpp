// Motion filters and prediction (warn/kinematics.h) against hand-computed kinematics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "warn/kinematics.h"
#include "warn/scenario_bench.h"

namespace p2cws::warn {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(AlongTrack, ConstantDecelerationStopsAtVSquaredOverTwoA) {
  // 50 km/h braking at 3.4 m/s^2: stops after v / a = 4.085 s in v^2 / (2 a) = 28.37 m.
  const double v = 50 / 3.6, a = -3.4;
  bool stopped = false;
  EXPECT_NEAR(AlongTrackDistanceM(v, a, 2.0, 3.0, &stopped), v * 2 - 1.7 * 4, 1e-12);
  EXPECT_FALSE(stopped);
  EXPECT_NEAR(AlongTrackDistanceM(v, a, 4.0, 3.0, &stopped), v * 4 - 1.7 * 16, 1e-12);
  EXPECT_FALSE(stopped);
  EXPECT_NEAR(AlongTrackDistanceM(v, a, 4.2, 3.0, &stopped), v * v / 6.8, 1e-12);
  EXPECT_TRUE(stopped);
  EXPECT_NEAR(AlongTrackDistanceM(v, a, 8.0, 3.0), 28.3678, 1e-4);  // stays stopped
  // A positive acceleration is held for max_accel_duration_s, then the speed is constant:
  // 10 m/s, +1 m/s^2 for 3 s (30 + 4.5 = 34.5 m, then 13 m/s) -> 34.5 + 13 * 2 = 60.5 m at 5 s.
  EXPECT_NEAR(AlongTrackDistanceM(10, 1, 5.0, 3.0), 60.5, 1e-12);
  EXPECT_NEAR(AlongTrackDistanceM(10, 0, 5.0, 3.0), 50.0, 1e-12);
}

TEST(PredictVehicle, BrakingVehicleRestsFromTheStopSample) {
  EngineConfig c;
  VehicleMotion m;
  m.position_m = {0, 0};
  m.heading = {0, 1};  // north
  m.speed_mps = 10;
  m.accel_mps2 = -4;  // stops after 2.5 s, 12.5 m
  const Trajectory t = PredictVehicle(m, c);
  ASSERT_EQ(t.points.size(), 161u);                                  // 8 s / 0.05 s + 1
  EXPECT_EQ(t.rest_from, 50);                                        // 2.5 s / 0.05 s
  EXPECT_NEAR(t.points[20].position_m.y, 10 * 1.0 - 2 * 1.0, 1e-9);  // t = 1 s: 8 m
  EXPECT_NEAR(t.points[20].speed_mps, 6, 1e-9);
  EXPECT_NEAR(t.points.back().position_m.y, 12.5, 1e-9);
  EXPECT_NEAR(t.points.back().position_m.x, 0, 1e-12);
  EXPECT_EQ(t.points.back().speed_mps, 0);
}

// A right turn: east along y = 0 to x = 0, a quarter circle of radius 10 (centre (0, -10)),
// then south along x = 10. Sampled finely so the chords stay within 1 mm of the circle.
Lane TurnLane() {
  Lane lane{"turn", {{-50, 0}}, 3.5};
  for (int i = 0; i <= 90; ++i) {
    const double a = kPi / 2 * i / 90;
    lane.centerline_m.emplace_back(10 * std::sin(a), -10 + 10 * std::cos(a));
  }
  lane.centerline_m.emplace_back(10, -60);
  return lane;
}

TEST(PredictVehicle, FollowsTheLaneThroughACurve) {
  EngineConfig c;
  const Lane lane = TurnLane();
  VehicleMotion m;
  m.position_m = {-10, 0};
  m.heading = {1, 0};
  m.speed_mps = 5;
  m.lane = &lane;
  const Trajectory t = PredictVehicle(m, c);
  // After 2 s: 10 m straight, at the start of the arc.
  EXPECT_NEAR(t.points[40].position_m.x, 0, 1e-6);
  EXPECT_NEAR(t.points[40].position_m.y, 0, 1e-6);
  // After 2 + (pi/2 * 10 / 2) / 5 s = 2 + pi/2 s: half-way round the arc (45 deg), heading
  // south-east. Sample 71 is t = 3.55 s, 0.0292 s past half-way: check against the circle.
  const double s_arc = 5 * (71 * 0.05 - 2.0);  // metres into the arc
  const double ang = s_arc / 10;
  EXPECT_NEAR(t.points[71].position_m.x, 10 * std::sin(ang), 2e-3);
  EXPECT_NEAR(t.points[71].position_m.y, -10 + 10 * std::cos(ang), 2e-3);
  EXPECT_NEAR(t.points[71].heading.x, std::cos(ang), 0.03);
  EXPECT_NEAR(t.points[71].heading.y, -std::sin(ang), 0.03);
  // After 8 s: 40 m = 10 straight + 15.708 arc + 14.292 south.
  EXPECT_NEAR(t.points.back().position_m.x, 10, 1e-3);
  EXPECT_NEAR(t.points.back().position_m.y, -10 - (40 - 10 - kPi * 5), 2e-3);
  EXPECT_NEAR(t.points.back().heading.y, -1, 1e-9);
  // A lateral offset is kept through the turn (1 m left of the centre-line = outside of a
  // right turn: radius 11).
  m.position_m = {-10, 1};
  const Trajectory off = PredictVehicle(m, c);
  EXPECT_NEAR(off.points.back().position_m.x, 11, 1e-3);
}

TEST(PredictVehicle, StraightWithoutALane) {
  EngineConfig c;
  VehicleMotion m;
  m.position_m = {1, 2};
  m.heading = {std::cos(kPi / 6), std::sin(kPi / 6)};
  m.speed_mps = 2;
  const Trajectory t = PredictVehicle(m, c);
  EXPECT_NEAR(t.points.back().position_m.x, 1 + 16 * std::cos(kPi / 6), 1e-9);
  EXPECT_NEAR(t.points.back().position_m.y, 2 + 16 * std::sin(kPi / 6), 1e-9);
  EXPECT_EQ(t.rest_from, -1);
}

TEST(MatchLane, ByOffsetAndHeadingWithHysteresis) {
  EngineConfig c;
  const std::vector<Lane> lanes = {{"east", {{-100, -1.75}, {100, -1.75}}, 3.5},
                                   {"west", {{100, 1.75}, {-100, 1.75}}, 3.5}};
  const cv::Point2d east(1, 0), west(-1, 0);
  EXPECT_EQ(MatchLane(lanes, {0, -1.5}, east, c), 0);
  EXPECT_EQ(MatchLane(lanes, {0, 1.5}, west, c), 1);
  // Driving east in the westbound lane: wrong direction there, 3.25 m from the eastbound
  // centre-line (more than 1.75 + 0.5): no lane.
  EXPECT_EQ(MatchLane(lanes, {0, 1.5}, east, c), -1);
  EXPECT_EQ(MatchLane(lanes, {0, -4.1}, east, c), -1);  // 2.35 m off: beyond 1.75 + 0.5
  EXPECT_EQ(MatchLane(lanes, {0, -3.9}, east, c), 0);   // 2.15 m off: within
  EXPECT_EQ(MatchLane(lanes, {0, -1.5}, cv::Point2d(0.6, -0.8), c), -1);  // 53 deg off > 45
  EXPECT_EQ(MatchLane(lanes, {0, -1.5}, cv::Point2d(0.8, -0.6), c), 0);   // 37 deg
  EXPECT_EQ(MatchLane(lanes, {0, -1.5}, std::nullopt, c), 0);             // unknown heading
  EXPECT_EQ(MatchLane(lanes, {0, 0.1}, std::nullopt, c), 1);     // nearer the westbound centre
  EXPECT_EQ(MatchLane(lanes, {0, 0.1}, std::nullopt, c, 0), 0);  // ... but keeps its lane
  EXPECT_EQ(MatchLane(lanes, {150, -1.75}, east, c), -1);        // past the lane's end
}

TEST(KinematicFilter, ConstantVelocityIsRecoveredExactlyFromCleanPositions) {
  const cv::Matx22d R(0.05 * 0.05, 0, 0, 0.05 * 0.05);
  KinematicFilter f(KinematicFilter::Model::kConstantVelocity, 0.05, 0, {0, 0}, R, 2.0, 0);
  for (int k = 1; k <= 60; ++k) {
    const int64_t t = k * 100000;  // 10 Hz
    f.PredictTo(t);
    f.UpdatePosition({1.2 * k * 0.1, -0.5 * k * 0.1}, R);
  }
  const auto e = f.EstimateAt(6000000);
  EXPECT_NEAR(e.velocity_mps.x, 1.2, 1e-3);
  EXPECT_NEAR(e.velocity_mps.y, -0.5, 1e-3);
  EXPECT_EQ(e.accel_mps2.x, 0);  // the constant-velocity model has no acceleration
  // Extrapolation without changing the filter: 1 s ahead.
  const auto ahead = f.EstimateAt(7000000);
  EXPECT_NEAR(ahead.position_m.x, 7.2 + 1.2, 2e-3);
  EXPECT_EQ(f.time_us(), 6000000);
}

TEST(KinematicFilter, ConstantAccelerationConverges) {
  const cv::Matx22d R(1e-4, 0, 0, 1e-4);
  KinematicFilter f(KinematicFilter::Model::kConstantAcceleration, 1.0, 0, {0, 0}, R, 15, 3);
  for (int k = 1; k <= 75; ++k) {  // 5 s at 15 Hz: x = 12 t - 1.5 t^2 (braking at 3 m/s^2)
    const int64_t t = static_cast<int64_t>(std::llround(k * 1e6 / 15));
    const double s = t * 1e-6;
    f.PredictTo(t);
    f.UpdatePosition({12 * s - 1.5 * s * s, 0}, R);
  }
  const auto e = f.EstimateAt(5000000);
  EXPECT_NEAR(e.velocity_mps.x, 12 - 3 * 5.0, 0.02);
  EXPECT_NEAR(e.accel_mps2.x, -3, 0.02);
}

TEST(KinematicFilter, ReportedVelocityIsFused) {
  // One position and one velocity report (an OBU's speed and heading) give the velocity at once.
  const cv::Matx22d R(0.09, 0, 0, 0.09);
  KinematicFilter f(KinematicFilter::Model::kConstantAcceleration, 1.0, 0, {5, 5}, R, 15, 3);
  f.UpdateVelocity({0, 12}, cv::Matx22d(0.09, 0, 0, 0.04));
  const auto e = f.EstimateAt(0);
  EXPECT_NEAR(e.velocity_mps.y, 12, 0.01);
  EXPECT_LT(e.VelocitySigma(), 0.31);
}

TEST(ExactLog, WithinTwoUlpOfLibmAndExactWhereTheAnswerIs) {
  EXPECT_EQ(ExactLog(1.0), 0.0);
  EXPECT_EQ(ExactLog(2.0), 0.693147180559945309417);  // e = 1, m = 1: exactly kLn2
  EXPECT_TRUE(std::isnan(ExactLog(0.0)));
  EXPECT_TRUE(std::isnan(ExactLog(-1.0)));
  EXPECT_TRUE(std::isnan(ExactLog(std::numeric_limits<double>::infinity())));
  EXPECT_TRUE(std::isnan(ExactLog(std::numeric_limits<double>::quiet_NaN())));
  std::mt19937_64 rng(11);
  double worst_ulp = 0;
  for (int i = 0; i < 100000; ++i) {
    // log-uniform over [2^-60, 2^4] (the polar method asks for s in (0, 1)), and the subnormals'
    // neighbourhood once.
    const double x = std::ldexp(1.0 + static_cast<double>(rng() >> 11) / 9007199254740992.0,
                                static_cast<int>(rng() % 64) - 60);
    const double ref = std::log(x);
    const double ulp = std::nextafter(std::fabs(ref), 1e308) - std::fabs(ref);
    worst_ulp = std::max(worst_ulp, std::fabs(ExactLog(x) - ref) / ulp);
  }
  EXPECT_LE(worst_ulp, 2.0);
  EXPECT_NEAR(ExactLog(std::numeric_limits<double>::denorm_min()), -744.440071921381, 1e-9);
}

TEST(GaussianNoise, PolarMethodIsBitExactAndStandardNormal) {
  GaussianNoise a(7), b(7);
  // The first pair by hand from the 64-bit outputs of mt19937_64(7) (the generator's output
  // sequence is fixed by the C++ standard): the first point inside the unit disc (seed 7's first
  // four points, the first at s = 1.066, are rejected).
  std::mt19937_64 rng(7);
  double u = 0, v = 0, s = 2;
  int rejected = -1;
  while (s >= 1) {
    u = 2 * (static_cast<double>(rng() >> 11) / 9007199254740992.0) - 1;
    v = 2 * (static_cast<double>(rng() >> 11) / 9007199254740992.0) - 1;
    s = u * u + v * v;
    ++rejected;
  }
  EXPECT_EQ(rejected, 4);
  const double f = std::sqrt(-2 * std::log(s) / s);
  EXPECT_NEAR(a.Next(), u * f, 1e-14);
  EXPECT_NEAR(a.Next(), v * f, 1e-14);
  // The same deviates, bit for bit, on every machine: these were printed (%a) on x86-64 and are
  // asserted unchanged under qemu-aarch64 by scripts/cross_arm64.sh.
  GaussianNoise c(7);
  const double expected[6] = {-0x1.f1f3c2f1a30bfp-1, 0x1.bed1e6a2baf15p-1,  0x1.74868e51a143dp+0,
                              0x1.183903ee6628ep-1,  -0x1.b9789b7066c65p-1, -0x1.9c1e13533bf62p+0};
  for (int i = 0; i < 1000; ++i) {
    const double x = c.Next();
    if (i < 6) {
      EXPECT_EQ(x, expected[i]) << "deviate " << i;
    }
  }
  EXPECT_EQ(c.Next(), 0x1.3d88950c4e6d2p-1);  // the 1001st
  b.Next();
  b.Next();
  double sum = 0, sum2 = 0, sum4 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a.Next();
    EXPECT_DOUBLE_EQ(x, b.Next());
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
  }
  EXPECT_NEAR(sum / n, 0, 0.01);   // standard error 1/sqrt(n) = 0.0022
  EXPECT_NEAR(sum2 / n, 1, 0.01);  // standard error sqrt(2/n) = 0.0032
  EXPECT_NEAR(sum4 / n, 3, 0.06);  // the normal's kurtosis; standard error sqrt(96/n) = 0.022
}

}  // namespace
}  // namespace p2cws::warn
