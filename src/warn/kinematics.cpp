#include "warn/kinematics.h"

#include <algorithm>
#include <cmath>

namespace p2cws::warn {
namespace {

constexpr double kPi = 3.14159265358979323846;
// State layout: position (0, 1), velocity (2, 3), acceleration (4, 5); x then y.
constexpr int kPos = 0, kVel = 2, kAcc = 4;

}  // namespace

KinematicFilter::KinematicFilter(Model model, double psd, int64_t t_us,
                                 const cv::Point2d& position_m, const cv::Matx22d& position_cov_m2,
                                 double speed_sigma_mps, double accel_sigma_mps2)
    : model_(model), psd_(psd), t_us_(t_us), x_(State::zeros()), P_(Covariance::zeros()) {
  x_(0) = position_m.x;
  x_(1) = position_m.y;
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) P_(kPos + r, kPos + c) = position_cov_m2(r, c);
  }
  P_(kVel, kVel) = P_(kVel + 1, kVel + 1) = speed_sigma_mps * speed_sigma_mps;
  if (model_ == Model::kConstantAcceleration) {
    P_(kAcc, kAcc) = P_(kAcc + 1, kAcc + 1) = accel_sigma_mps2 * accel_sigma_mps2;
  }
}

void KinematicFilter::Transition(double dt, cv::Matx66d* F, cv::Matx66d* Q) const {
  *F = cv::Matx66d::eye();
  *Q = cv::Matx66d::zeros();
  const double q = psd_;
  for (int a = 0; a < 2; ++a) {
    const int p = kPos + a, v = kVel + a, ac = kAcc + a;
    (*F)(p, v) = dt;
    if (model_ == Model::kConstantAcceleration) {
      (*F)(p, ac) = 0.5 * dt * dt;
      (*F)(v, ac) = dt;
      // White-noise jerk (Bar-Shalom et al. 2001, eq. 6.2.3-7).
      const double d2 = dt * dt, d3 = d2 * dt, d4 = d3 * dt, d5 = d4 * dt;
      (*Q)(p, p) = q * d5 / 20;
      (*Q)(p, v) = (*Q)(v, p) = q * d4 / 8;
      (*Q)(p, ac) = (*Q)(ac, p) = q * d3 / 6;
      (*Q)(v, v) = q * d3 / 3;
      (*Q)(v, ac) = (*Q)(ac, v) = q * d2 / 2;
      (*Q)(ac, ac) = q * dt;
    } else {
      // White-noise acceleration (Bar-Shalom et al. 2001, eq. 6.2.2-12).
      (*Q)(p, p) = q * dt * dt * dt / 3;
      (*Q)(p, v) = (*Q)(v, p) = q * dt * dt / 2;
      (*Q)(v, v) = q * dt;
    }
  }
}

void KinematicFilter::PredictTo(int64_t t_us) {
  if (t_us <= t_us_) return;
  cv::Matx66d F, Q;
  Transition(static_cast<double>(t_us - t_us_) * 1e-6, &F, &Q);
  x_ = F * x_;
  P_ = F * P_ * F.t() + Q;
  t_us_ = t_us;
}

void KinematicFilter::Update(int offset, const cv::Point2d& z, const cv::Matx22d& R) {
  cv::Matx<double, 2, 6> H = cv::Matx<double, 2, 6>::zeros();
  H(0, offset) = 1;
  H(1, offset + 1) = 1;
  const cv::Matx21d y(z.x - x_(offset), z.y - x_(offset + 1));
  const cv::Matx22d S = H * P_ * H.t() + R;
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);  // > 0: P and R are positive
  const cv::Matx22d S_inv(S(1, 1) / det, -S(0, 1) / det, -S(1, 0) / det, S(0, 0) / det);
  const cv::Matx<double, 6, 2> K = P_ * H.t() * S_inv;
  x_ = x_ + K * y;
  // Joseph form: stays symmetric positive semi-definite with large initial variances.
  const cv::Matx66d I_KH = cv::Matx66d::eye() - K * H;
  P_ = I_KH * P_ * I_KH.t() + K * R * K.t();
}

void KinematicFilter::UpdatePosition(const cv::Point2d& z_m, const cv::Matx22d& cov_m2) {
  Update(kPos, z_m, cov_m2);
}

void KinematicFilter::UpdateVelocity(const cv::Point2d& z_mps, const cv::Matx22d& cov_m2s2) {
  Update(kVel, z_mps, cov_m2s2);
}

KinematicFilter::Estimate KinematicFilter::EstimateAt(int64_t t_us) const {
  State x = x_;
  Covariance P = P_;
  if (t_us > t_us_) {
    cv::Matx66d F, Q;
    Transition(static_cast<double>(t_us - t_us_) * 1e-6, &F, &Q);
    x = F * x;
    P = F * P * F.t() + Q;
  }
  Estimate e;
  e.position_m = {x(kPos), x(kPos + 1)};
  e.velocity_mps = {x(kVel), x(kVel + 1)};
  e.accel_mps2 = {x(kAcc), x(kAcc + 1)};
  e.velocity_cov =
      cv::Matx22d(P(kVel, kVel), P(kVel, kVel + 1), P(kVel + 1, kVel), P(kVel + 1, kVel + 1));
  e.accel_cov =
      cv::Matx22d(P(kAcc, kAcc), P(kAcc, kAcc + 1), P(kAcc + 1, kAcc), P(kAcc + 1, kAcc + 1));
  return e;
}

double KinematicFilter::Estimate::VelocitySigma() const {
  return std::sqrt(std::max(velocity_cov(0, 0), velocity_cov(1, 1)));
}

double AlongTrackDistanceM(double v, double a, double t, double max_accel_duration_s,
                           bool* stopped) {
  if (stopped) *stopped = false;
  if (a < 0) {
    const double t_stop = v / -a;
    if (t >= t_stop) {
      if (stopped) *stopped = true;
      return v * t_stop / 2;  // v t_stop + a t_stop^2 / 2
    }
    return v * t + 0.5 * a * t * t;
  }
  const double ta = std::min(t, max_accel_duration_s);
  return v * t + a * ta * (t - ta / 2);  // accelerate for ta, then cruise at v + a ta
}

Trajectory PredictVehicle(const VehicleMotion& m, const EngineConfig& c) {
  Trajectory traj;
  traj.step_s = c.step_s;
  const int n = static_cast<int>(std::floor(c.horizon_s / c.step_s + 1e-9));
  traj.points.reserve(n + 1);
  double s0 = 0, lateral = 0;
  if (m.lane) {
    const core::PolylineProjection pr =
        core::ProjectOntoPolyline(m.lane->centerline_m, m.position_m);
    s0 = pr.s;
    lateral = pr.lateral;
  }
  for (int k = 0; k <= n; ++k) {
    const double t = k * c.step_s;
    bool stopped = false;
    const double s =
        AlongTrackDistanceM(m.speed_mps, m.accel_mps2, t, c.max_accel_duration_s, &stopped);
    if (stopped && traj.rest_from < 0) traj.rest_from = k;
    TrajectoryPoint p;
    if (m.lane) {
      cv::Point2d tangent;
      const cv::Point2d on_line = core::PointAtArcLength(m.lane->centerline_m, s0 + s, &tangent);
      p.position_m = on_line + lateral * cv::Point2d(-tangent.y, tangent.x);
      p.heading = tangent;
    } else {
      p.position_m = m.position_m + s * m.heading;
      p.heading = m.heading;
    }
    const double ta = std::min(t, c.max_accel_duration_s);
    p.speed_mps =
        stopped ? 0 : std::max(0.0, m.speed_mps + m.accel_mps2 * (m.accel_mps2 < 0 ? t : ta));
    traj.points.push_back(p);
  }
  return traj;
}

Trajectory PredictPedestrian(const cv::Point2d& position_m, const cv::Point2d& velocity_mps,
                             const EngineConfig& c) {
  Trajectory traj;
  traj.step_s = c.step_s;
  const int n = static_cast<int>(std::floor(c.horizon_s / c.step_s + 1e-9));
  traj.points.reserve(n + 1);
  const double speed = core::Norm(velocity_mps);
  const cv::Point2d heading = speed > 0 ? velocity_mps * (1 / speed) : cv::Point2d(1, 0);
  for (int k = 0; k <= n; ++k) {
    traj.points.push_back({position_m + (k * c.step_s) * velocity_mps, heading, speed});
  }
  return traj;
}

std::optional<double> LaneMatchCost(const Lane& lane, const cv::Point2d& position_m,
                                    const std::optional<cv::Point2d>& heading,
                                    const EngineConfig& c) {
  const double cos_max = std::cos(c.lane_max_heading_deg * kPi / 180);
  const core::PolylineProjection pr = core::ProjectOntoPolyline(lane.centerline_m, position_m);
  const double half = lane.width_m / 2 + c.lane_margin_m;
  // Beyond either end of the centre-line the projection is the end point: measure the true
  // distance there so that a vehicle past the lane's end is not matched to it.
  const double offset = core::Norm(position_m - pr.point);
  if (offset > half) return std::nullopt;
  double heading_cost = 0;
  if (heading) {
    const double cosang = heading->dot(pr.tangent);
    if (cosang < cos_max) return std::nullopt;
    heading_cost = (1 - cosang) / std::max(1e-9, 1 - cos_max);
  }
  return offset / half + heading_cost;
}

int MatchLane(const std::vector<Lane>& lanes, const cv::Point2d& position_m,
              const std::optional<cv::Point2d>& heading, const EngineConfig& c, int previous) {
  int best = -1;
  double best_cost = 0;
  for (size_t i = 0; i < lanes.size(); ++i) {
    const std::optional<double> cost = LaneMatchCost(lanes[i], position_m, heading, c);
    if (!cost) continue;
    if (static_cast<int>(i) == previous) return previous;  // hysteresis: keep the lane
    if (best < 0 || *cost < best_cost) {
      best = static_cast<int>(i);
      best_cost = *cost;
    }
  }
  return best;
}

}  // namespace p2cws::warn
