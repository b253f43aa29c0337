// Orientation maths: eq. (4) + the paper's angle convention on a canonical skeleton, eq. (3),
// circular error / accuracy / MAE on hand-made arrays, and the calibration fit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "eval/orientation_eval.h"
#include "orientation/orientation.h"

namespace p2cws::orientation {
using namespace p2cws::eval;  // NOLINT(google-build-using-namespace)
namespace {

constexpr double kPi = 3.14159265358979323846;

// A standing person facing the camera in BlazePose's world frame (x image-right, y down,
// z away from the camera, metres, hip centre at the origin). Facing the camera, the person's
// left side is on the image's right (+x), and the nose and eyes are nearer the camera (-z).
core::Pose3D CanonicalFacingCamera() {
  core::Pose3D p;
  auto set = [&](int i, double x, double y, double z) {
    p.world[i] = {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
  };
  set(core::kLeftShoulder, 0.18, -0.50, 0.0);
  set(core::kRightShoulder, -0.18, -0.50, 0.0);
  set(core::kLeftHip, 0.10, 0.0, 0.0);
  set(core::kRightHip, -0.10, 0.0, 0.0);
  set(core::kLeftEye, 0.03, -0.68, -0.08);
  set(core::kRightEye, -0.03, -0.68, -0.08);
  set(core::kLeftEar, 0.07, -0.67, 0.0);
  set(core::kRightEar, -0.07, -0.67, 0.0);
  set(core::kNose, 0.0, -0.66, -0.10);
  return p;
}

// Rotates every world landmark about the vertical (y) axis by `yaw_deg`:
// (x, z) -> (x cos + z sin, -x sin + z cos). For the facing direction (0, 0, -1) this gives
// (-sin, 0, -cos): +90 turns a person who faces the camera to face the image's left.
core::Pose3D RotateAboutVertical(const core::Pose3D& in, double yaw_deg) {
  const double a = yaw_deg * kPi / 180, c = std::cos(a), s = std::sin(a);
  core::Pose3D out = in;
  for (auto& w : out.world) {
    const double x = w.x_m, z = w.z_m;
    w.x_m = static_cast<float>(c * x + s * z);
    w.z_m = static_cast<float>(-s * x + c * z);
  }
  return out;
}

// Rotates about the x axis as a camera looking down by `pitch_deg` sees a world direction:
// v_camera = (x, c y - s z, s y + c z).
core::Pose3D SeenFromPitchedCamera(const core::Pose3D& in, double pitch_deg) {
  const double a = pitch_deg * kPi / 180, c = std::cos(a), s = std::sin(a);
  core::Pose3D out = in;
  for (auto& w : out.world) {
    const double y = w.y_m, z = w.z_m;
    w.y_m = static_cast<float>(c * y - s * z);
    w.z_m = static_cast<float>(s * y + c * z);
  }
  return out;
}

TEST(PaperAngle, AnchorsOfTheConvention) {
  // Sec. VI-A: 0 deg along (-1, 0, 0), clockwise seen from above, z < 0 gives 180..360.
  EXPECT_NEAR(*PaperAngleDeg({-1, 0, 0}), 0.0, 1e-9);     // facing image-left
  EXPECT_NEAR(*PaperAngleDeg({0, 0, 1}), 90.0, 1e-9);     // facing away from the camera
  EXPECT_NEAR(*PaperAngleDeg({1, 0, 0}), 180.0, 1e-9);    // facing image-right
  EXPECT_NEAR(*PaperAngleDeg({0, 0, -1}), 270.0, 1e-9);   // facing the camera
  EXPECT_NEAR(*PaperAngleDeg({-1, 0, -1}), 315.0, 1e-9);  // towards the camera and left
  EXPECT_NEAR(*PaperAngleDeg({-1, 0.7, 1}), 45.0, 1e-9);  // the vertical part is ignored
  // Equal to the inner-product form: acos(<d, (-1,0,0)> / |d|) for z >= 0, 360 - that for z < 0.
  for (double x : {-0.9, -0.2, 0.3, 0.8}) {
    for (double z : {-0.7, -0.1, 0.2, 0.9}) {
      const double inner = std::acos(-x / std::hypot(x, z)) * 180 / kPi;
      EXPECT_NEAR(*PaperAngleDeg({x, 0, z}), z < 0 ? 360 - inner : inner, 1e-9) << x << "," << z;
    }
  }
  EXPECT_FALSE(PaperAngleDeg({0, 1, 0}).has_value());  // vertical: no horizontal component
  EXPECT_EQ(WrapDeg(-0.0), 0.0);
  EXPECT_LT(WrapDeg(-1e-13), 360.0);
  EXPECT_NEAR(WrapDeg(725), 5, 1e-12);
}

TEST(BodyOrientation, CanonicalSkeletonFacesTheCamera) {
  const auto line = BodyOrientation(CanonicalFacingCamera());
  ASSERT_TRUE(line.has_value());
  EXPECT_NEAR(line->direction_world.z, -1.0, 1e-9);  // out of the chest, towards the camera
  EXPECT_NEAR(line->direction_world.x, 0.0, 1e-9);
  // Through the centroid of the two shoulders and the hip centre (eq. (4)).
  EXPECT_NEAR(line->origin_world_m.y, (-0.5 - 0.5 + 0.0) / 3, 1e-6);
  EXPECT_NEAR(*PaperAngleDeg(line->direction_world), 270.0, 1e-6);
  EXPECT_STREQ(FacingName(270), "towards camera");
}

TEST(BodyOrientation, YawEvery15DegreesComesBack) {
  const core::Pose3D base = CanonicalFacingCamera();
  for (int yaw = 0; yaw < 360; yaw += 15) {
    const auto body = BodyOrientation(RotateAboutVertical(base, yaw));
    ASSERT_TRUE(body.has_value()) << yaw;
    // Facing the camera is 270; +90 of this rotation faces image-left (0), so angle = 270 + yaw.
    const double expected = std::fmod(270.0 + yaw, 360.0);
    EXPECT_LE(CircularErrorDeg(*PaperAngleDeg(body->direction_world), expected), 0.5) << yaw;
    const auto head = HeadOrientation(RotateAboutVertical(base, yaw));
    ASSERT_TRUE(head.has_value());
    EXPECT_LE(CircularErrorDeg(*PaperAngleDeg(head->direction_world), expected), 0.5) << yaw;
  }
}

TEST(BodyOrientation, MirroredLeftRightFlipsTheDirection) {
  core::Pose3D p = CanonicalFacingCamera();
  std::swap(p.world[core::kLeftShoulder], p.world[core::kRightShoulder]);
  std::swap(p.world[core::kLeftHip], p.world[core::kRightHip]);
  EXPECT_NEAR(*PaperAngleDeg(BodyOrientation(p)->direction_world), 90.0, 1e-6);
}

TEST(BodyOrientation, DegenerateAndNonFiniteGiveNothing) {
  core::Pose3D p;  // all zeros
  EXPECT_FALSE(BodyOrientation(p).has_value());
  EXPECT_FALSE(HeadOrientation(p).has_value());
  p = CanonicalFacingCamera();
  p.world[core::kLeftShoulder].x_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(BodyOrientation(p).has_value());
}

TEST(CircularError, HandComputed) {
  EXPECT_DOUBLE_EQ(CircularErrorDeg(350, 10), 20);
  EXPECT_DOUBLE_EQ(CircularErrorDeg(10, 350), 20);
  EXPECT_DOUBLE_EQ(CircularErrorDeg(0, 180), 180);
  EXPECT_DOUBLE_EQ(CircularErrorDeg(90, 271), 179);
  EXPECT_NEAR(CircularErrorDeg(-30, 330), 0, 1e-12);
  EXPECT_NEAR(CircularErrorDeg(720.5, 0.5), 0, 1e-12);
  EXPECT_DOUBLE_EQ(CircularErrorDeg(45, 0), 45);
}

TEST(Score, HandMadeArraysWithAMiss) {
  const std::vector<std::optional<double>> est = {10, 100, std::nullopt, 200, 359, 22.5};
  const std::vector<double> gt = {0, 90, 45, 250, 10, 0};
  // errors: 10, 10, miss, 50, 11, 22.5 (on the threshold: counts, I = {e <= D})
  const OrientationScore s = ScoreOrientation(est, gt);
  EXPECT_EQ(s.people, 6);
  EXPECT_EQ(s.estimated, 5);
  EXPECT_EQ(s.misses, 1);
  ASSERT_EQ(s.accuracy_pct.size(), 2u);
  EXPECT_NEAR(s.accuracy_pct[0], 100.0 * 4 / 6, 1e-9);  // 10, 10, 11, 22.5
  EXPECT_NEAR(s.accuracy_pct[1], 100.0 * 4 / 6, 1e-9);  // 50 > 45, the miss never counts
  EXPECT_NEAR(s.mae_deg, (10 + 10 + 90 + 50 + 11 + 22.5) / 6, 1e-9);
  EXPECT_NEAR(s.mae_found_deg, (10 + 10 + 50 + 11 + 22.5) / 5, 1e-9);
  EXPECT_NEAR(s.median_deg, 11, 1e-9);
  EXPECT_NEAR(s.max_deg, 50, 1e-9);
  EXPECT_NEAR(s.min_deg, 10, 1e-9);
  EXPECT_TRUE(std::isnan(s.errors_deg[2]));
  ScoreConfig worst;
  worst.miss_error_deg = 180;
  EXPECT_NEAR(ScoreOrientation(est, gt, worst).mae_deg, (10 + 10 + 180 + 50 + 11 + 22.5) / 6, 1e-9);
  EXPECT_THROW(ScoreOrientation({1.0}, {1.0, 2.0}), core::Error);
}

std::vector<cv::Point3d> Directions(const std::vector<double>& paper_deg) {
  std::vector<cv::Point3d> d;
  d.reserve(paper_deg.size());
  for (double a : paper_deg) d.push_back(DirectionFromPaperAngle(a));
  return d;
}

TEST(Calibration, RecoversAConstantOffset) {
  const std::vector<double> raw = {0, 40, 95, 170, 200, 260, 300, 350};
  std::vector<double> truth;
  truth.reserve(raw.size());
  for (double a : raw) truth.push_back(WrapDeg(a + 30));
  CalibrationFitConfig fit;
  const AngleCalibration c = FitCalibration(Directions(raw), truth, fit);
  EXPECT_EQ(c.sign, 1);
  EXPECT_NEAR(c.offset_deg, 30, 0.05);
  EXPECT_NEAR(c.pitch_deg, 0, 1e-9);
  EXPECT_NEAR(c.fitted_raw_mae_deg, 30, 1e-6);
  EXPECT_LT(c.fitted_mae_deg, 0.05);
  EXPECT_NEAR(*CalibratedAngleDeg(DirectionFromPaperAngle(10), c), 40, 0.05);
}

TEST(Calibration, RecoversAMirroredAxis) {
  const std::vector<double> raw = {0, 40, 95, 170, 200, 260, 300, 350};
  std::vector<double> truth;
  truth.reserve(raw.size());
  for (double a : raw) truth.push_back(WrapDeg(100 - a));
  const AngleCalibration c = FitCalibration(Directions(raw), truth, {});
  EXPECT_EQ(c.sign, -1);
  EXPECT_NEAR(c.offset_deg, 100, 0.05);
  CalibrationFitConfig no_sign;
  no_sign.fit_sign = false;
  EXPECT_EQ(FitCalibration(Directions(raw), truth, no_sign).sign, 1);
}

TEST(Calibration, RecoversCameraPitch) {
  // Skeletons at 8 yaws seen by a camera looking down 35 deg: the raw angle of the diagonals is
  // squeezed towards the profile views; the pitch fit undoes it.
  const core::Pose3D base = CanonicalFacingCamera();
  std::vector<cv::Point3d> dirs;
  std::vector<double> truth;
  for (int yaw = 0; yaw < 360; yaw += 45) {
    const core::Pose3D seen = SeenFromPitchedCamera(RotateAboutVertical(base, yaw + 10), 35);
    dirs.push_back(BodyOrientation(seen)->direction_world);
    truth.push_back(WrapDeg(270 + yaw + 10));
  }
  CalibrationFitConfig fit;
  fit.fit_pitch = true;
  const AngleCalibration c = FitCalibration(dirs, truth, fit);
  EXPECT_GT(c.fitted_raw_mae_deg, 3.0);  // the pitch really distorts
  EXPECT_NEAR(c.pitch_deg, 35, 1.0);
  EXPECT_LT(c.fitted_mae_deg, 0.5);
  EXPECT_NEAR(c.offset_deg, 0, 0.5);
}

TEST(Calibration, RefusesTooFewPeople) {
  EXPECT_THROW(FitCalibration(Directions({10, 20}), {10, 20}, {}), core::Error);
}

TEST(Calibration, SaveLoadRoundTripAndErrors) {
  CalibrationSet set;
  set.global.sign = -1;
  set.global.offset_deg = 12.5;
  set.global.pitch_deg = 20;
  set.global.fitted_people = 9;
  set.per_camera["cam_a"].offset_deg = -7;
  set.fitted_on = "calib.csv";
  set.fitted_on_content_hash = "0123456789abcdef";
  set.fitted_sample_keys = {"vtest.avi#1|1,2,3,4"};
  const std::string path = ::testing::TempDir() + "/orientation_calibration.json";
  SaveCalibration(set, path);
  const CalibrationSet back = LoadCalibration(path);
  EXPECT_EQ(back.global.sign, -1);
  EXPECT_DOUBLE_EQ(back.global.offset_deg, 12.5);
  EXPECT_DOUBLE_EQ(back.global.pitch_deg, 20);
  EXPECT_DOUBLE_EQ(back.For("cam_a").offset_deg, -7);
  EXPECT_DOUBLE_EQ(back.For("unknown").offset_deg, 12.5);  // falls back to global
  EXPECT_EQ(back.fitted_sample_keys, set.fitted_sample_keys);
  EXPECT_EQ(back.fitted_on_content_hash, set.fitted_on_content_hash);

  const std::string bad = ::testing::TempDir() + "/orientation_calibration_bad.json";
  FILE* f = std::fopen(bad.c_str(), "w");
  std::fputs("{\"format\": \"p2cws-orientation-calibration\", \"global\": {\"sign\": 2}}", f);
  std::fclose(f);
  try {
    LoadCalibration(bad);
    FAIL() << "sign 2 accepted";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("global.sign"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadCalibration(::testing::TempDir() + "/does_not_exist.json"), core::Error);
}

// FNV-1a 64 known answers: the published test vectors (Fowler/Noll/Vo; IETF
// draft-eastlake-fnv) for "", "a" and "foobar", and a 40000-byte file (bytes i % 251) that spans
// the reader's 16 KiB buffers, computed with an independent Python implementation.
TEST(FileContentHash, KnownAnswers) {
  auto hash_of = [](const std::string& name, const std::string& bytes) {
    const std::string path = ::testing::TempDir() + "/fnv_" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    return FileContentHash(path);
  };
  EXPECT_EQ(hash_of("empty", ""), "cbf29ce484222325");
  EXPECT_EQ(hash_of("a", "a"), "af63dc4c8601ec8c");
  EXPECT_EQ(hash_of("foobar", "foobar"), "85944171f73967e8");
  std::string big(40000, '\0');
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i % 251);
  EXPECT_EQ(hash_of("big", big), "d690cd5539db7e65");
  EXPECT_THROW(FileContentHash(::testing::TempDir() + "/fnv_absent"), core::Error);
}

}  // namespace
}  // namespace p2cws::orientation
