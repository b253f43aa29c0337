#include "orientation/orientation.h"

#include <cmath>

#include "core/geometry2d.h"

namespace p2cws::orientation {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

cv::Point3d World(const core::Pose3D& pose, int landmark) {
  const auto& w = pose.world[landmark];
  return {w.x_m, w.y_m, w.z_m};
}

bool Finite(const cv::Point3d& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

}  // namespace

std::optional<OrientationLine> BodyOrientation(const core::Pose3D& pose,
                                               const OrientationConfig& config) {
  const cv::Point3d shoulder_l = World(pose, core::kLeftShoulder);
  const cv::Point3d shoulder_r = World(pose, core::kRightShoulder);
  const cv::Point3d hip_m = 0.5 * (World(pose, core::kLeftHip) + World(pose, core::kRightHip));
  // eq. (4): direction (s_l - h_m) x (s_r - h_m), through the centroid of the three joints.
  const cv::Point3d normal = (shoulder_l - hip_m).cross(shoulder_r - hip_m);
  const double len = std::sqrt(normal.dot(normal));
  if (!Finite(normal) || !(len > config.min_body_normal_m2)) return std::nullopt;
  return OrientationLine{(shoulder_l + shoulder_r + hip_m) * (1.0 / 3.0), normal * (1.0 / len)};
}

std::optional<OrientationLine> HeadOrientation(const core::Pose3D& pose,
                                               const OrientationConfig& config) {
  const cv::Point3d eyes_m = 0.5 * (World(pose, core::kLeftEye) + World(pose, core::kRightEye));
  // eq. (3) uses (head + jaw) / 2; BlazePose's ears are the closest landmarks to that point.
  const cv::Point3d head_m = 0.5 * (World(pose, core::kLeftEar) + World(pose, core::kRightEar));
  const cv::Point3d d = eyes_m - head_m;
  const double len = std::sqrt(d.dot(d));
  if (!Finite(d) || !(len > config.min_head_vector_m)) return std::nullopt;
  return OrientationLine{eyes_m, d * (1.0 / len)};
}

double WrapDeg(double angle_deg) {
  double a = std::fmod(angle_deg, 360.0);
  if (a < 0) a += 360.0;
  if (a >= 360.0) a -= 360.0;  // fmod of a tiny negative number + 360 can round to 360
  return a;
}

std::optional<double> PaperAngleDeg(const cv::Point3d& d) {
  // Sec. VI-A: the angle with (-1, 0, 0) by the inner product in the ground plane (x, z),
  // acos(-x / |(x, z)|) in [0, 180], and 360 minus it where z < 0; that is atan2(z, -x).
  const double horizontal = core::Hypot(d.x, d.z);
  if (!std::isfinite(horizontal) || horizontal < 1e-12) return std::nullopt;
  return WrapDeg(std::atan2(d.z, -d.x) * kRadToDeg);
}

cv::Point3d DirectionFromPaperAngle(double angle_deg) {
  const double a = angle_deg / kRadToDeg;
  return {-std::cos(a), 0.0, std::sin(a)};
}

const char* FacingName(double a) {
  static const char* const kNames[8] = {"left",  "away-left",     "away",           "away-right",
                                        "right", "towards-right", "towards camera", "towards-left"};
  const int bin = static_cast<int>(std::floor(WrapDeg(a + 22.5) / 45.0)) % 8;
  return kNames[bin];
}

PoseOrientation OrientationOf(const core::Pose3D& pose, const OrientationConfig& config) {
  PoseOrientation o;
  o.body = BodyOrientation(pose, config);
  o.head = HeadOrientation(pose, config);
  if (o.body) o.body_deg = PaperAngleDeg(o.body->direction_world);
  if (o.head) o.head_deg = PaperAngleDeg(o.head->direction_world);
  return o;
}

}  // namespace p2cws::orientation
