#include "orientation/track_orientation.h"

#include <cmath>

#include "core/geometry2d.h"
#include "orientation/orientation.h"

namespace p2cws::orientation {

namespace {
constexpr double kPi = 3.14159265358979323846;
cv::Point2d Unit(double deg) { return {std::cos(deg * kPi / 180), std::sin(deg * kPi / 180)}; }
double Deg(const cv::Point2d& u) { return WrapDeg(std::atan2(u.y, u.x) * 180 / kPi); }
}  // namespace

std::optional<double> MotionPaperAngleDeg(double vx, double vy) {
  // Image right is world +x; up the image (vy < 0) is away from the camera, world +z.
  return PaperAngleDeg(cv::Point3d(vx, 0, -vy));
}

TrackOrientation OrientationTracker::Update(int id, int64_t t_us, std::optional<double> body_deg,
                                            std::optional<double> head_deg, double vx, double vy,
                                            double box_h) {
  State& s = tracks_[id];
  const double dt = s.body.valid || s.head.valid ? (t_us - s.t_us) * 1e-6 : 0;
  s.t_us = t_us;
  const double a = config_.tau_s > 0 && dt > 0 ? 1 - std::exp(-dt / config_.tau_s) : 1.0;
  auto step = [&](Circular* c, std::optional<cv::Point2d> u) {
    if (!u) return;
    if (!c->valid) {
      c->u = *u;
      c->valid = true;
      return;
    }
    cv::Point2d n = c->u + a * (*u - c->u);
    const double len = core::Hypot(n.x, n.y);
    // Opposite directions blended half-way cancel out: take the new one.
    c->u = len > 1e-9 ? n * (1 / len) : *u;
  };
  std::optional<cv::Point2d> body =
      body_deg ? std::optional<cv::Point2d>(Unit(*body_deg)) : std::nullopt;
  const bool moving = box_h > 0 && core::Hypot(vx, vy) / box_h > config_.min_motion_heights_per_s;
  if (moving && config_.motion_weight > 0) {
    if (auto m = MotionPaperAngleDeg(vx, vy)) {
      const cv::Point2d um = Unit(*m);
      if (!body) {
        body = um;
      } else {
        cv::Point2d f = (1 - config_.motion_weight) * *body + config_.motion_weight * um;
        const double len = core::Hypot(f.x, f.y);
        body = len > 1e-9 ? f * (1 / len) : um;
      }
    }
  }
  step(&s.body, body);
  step(&s.head, head_deg ? std::optional<cv::Point2d>(Unit(*head_deg)) : std::nullopt);
  TrackOrientation out;
  if (s.body.valid) out.body_deg = Deg(s.body.u);
  if (s.head.valid) out.head_deg = Deg(s.head.u);
  return out;
}

}  // namespace p2cws::orientation
