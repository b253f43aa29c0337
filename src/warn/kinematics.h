// Motion estimation and prediction for the warning engine.
//
// KinematicFilter: a Kalman filter on the ground plane, state (x, y, vx, vy, ax, ay) in metres,
// m/s, m/s^2. Two models (Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking
// and Navigation", 2001, sec. 6.2.2-6.2.3):
//   * constant velocity (pedestrians): continuous white-noise acceleration of PSD q (m^2/s^3);
//     the acceleration components stay exactly 0;
//   * constant acceleration (vehicles): continuous white-noise jerk of PSD q (m^2/s^5).
// Why a Kalman filter rather than a windowed least-squares fit: observations arrive at irregular
// times (camera frames, dropped frames, asynchronous OBU reports) and from different sensors
// (positions, and a vehicle's own speed and heading); the filter takes each at its own time with
// its own noise and gives a covariance that says when the estimate is good enough to act on.
//
// Prediction: a vehicle in a lane moves along the lane centre-line (keeping its lateral offset,
// so a turning vehicle follows the turn), otherwise straight along its heading; in both cases with
// constant along-track acceleration, stopping at v = 0. A pedestrian moves at constant velocity.
// Trajectories are sampled at t_k = k * step_s, k = 0 .. horizon_s / step_s.
//
// Pure functions and value types; no I/O, no allocation beyond the returned vectors.
#pragma once

#include <cstdint>
#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>
#include <optional>
#include <vector>

#include "warn/config.h"
#include "warn/types.h"

namespace p2cws::warn {

class KinematicFilter {
 public:
  enum class Model { kConstantVelocity, kConstantAcceleration };
  using State = cv::Matx<double, 6, 1>;
  using Covariance = cv::Matx<double, 6, 6>;

  // Starts at `position_m` (covariance `position_cov_m2`) at rest, with the given velocity and
  // acceleration sigmas (the acceleration sigma is ignored for the constant-velocity model).
  KinematicFilter(Model model, double psd, int64_t t_us, const cv::Point2d& position_m,
                  const cv::Matx22d& position_cov_m2, double speed_sigma_mps,
                  double accel_sigma_mps2);

  // Advances the state to t_us (>= time_us(); an earlier time is ignored).
  void PredictTo(int64_t t_us);
  // Fuses a position (metres) or velocity (m/s) measurement at the current time.
  void UpdatePosition(const cv::Point2d& z_m, const cv::Matx22d& cov_m2);
  void UpdateVelocity(const cv::Point2d& z_mps, const cv::Matx22d& cov_m2s2);

  struct Estimate {
    cv::Point2d position_m, velocity_mps, accel_mps2;
    cv::Matx22d velocity_cov, accel_cov;
    double VelocitySigma() const;  // largest per-axis sigma, m/s
  };
  // The state extrapolated to t_us (>= time_us()), without changing the filter.
  Estimate EstimateAt(int64_t t_us) const;

  int64_t time_us() const { return t_us_; }
  const State& state() const { return x_; }
  const Covariance& covariance() const { return P_; }

 private:
  void Transition(double dt_s, cv::Matx66d* F, cv::Matx66d* Q) const;
  void Update(int offset, const cv::Point2d& z, const cv::Matx22d& R);

  Model model_;
  double psd_;
  int64_t t_us_;
  State x_;
  Covariance P_;
};

// A predicted trajectory sampled every step_s from now.
struct TrajectoryPoint {
  cv::Point2d position_m;
  cv::Point2d heading{1, 0};  // unit direction of travel (vehicles; pedestrians: any)
  double speed_mps = 0;
};
struct Trajectory {
  double step_s = 0.05;
  std::vector<TrajectoryPoint> points;
  int rest_from = -1;  // first sample at which a braking vehicle has stopped, -1 when it does not
};

// The motion a vehicle prediction starts from.
struct VehicleMotion {
  cv::Point2d position_m;
  cv::Point2d heading{1, 0};   // unit
  double speed_mps = 0;        // along the heading / lane, >= 0
  double accel_mps2 = 0;       // along-track, after deadband and clamping
  const Lane* lane = nullptr;  // predicted along this lane when set
};

// Along-track distance after t_s under constant acceleration, stopping at v = 0 (a < 0) and
// holding a positive acceleration for at most max_accel_duration_s. *stopped (optional) is set
// when the vehicle is at rest at t_s.
double AlongTrackDistanceM(double speed_mps, double accel_mps2, double t_s,
                           double max_accel_duration_s, bool* stopped = nullptr);

Trajectory PredictVehicle(const VehicleMotion& motion, const EngineConfig& config);
Trajectory PredictPedestrian(const cv::Point2d& position_m, const cv::Point2d& velocity_mps,
                             const EngineConfig& config);

// The lane a vehicle at `position_m` heading `heading` (unit; nullopt: unknown) is driving in:
// |lateral offset| <= width/2 + lane_margin_m and heading within lane_max_heading_deg of the
// lane's direction; the best match by offset and heading, `previous` preferred while it still
// qualifies. -1 when none.
// The match cost of one lane by those criteria (offset / half-width + heading cost in [0, 1]);
// nullopt when the lane does not qualify.
std::optional<double> LaneMatchCost(const Lane& lane, const cv::Point2d& position_m,
                                    const std::optional<cv::Point2d>& heading,
                                    const EngineConfig& config);
int MatchLane(const std::vector<Lane>& lanes, const cv::Point2d& position_m,
              const std::optional<cv::Point2d>& heading, const EngineConfig& config,
              int previous = -1);

}  // namespace p2cws::warn
