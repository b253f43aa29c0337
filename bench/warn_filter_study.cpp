// The noise study behind the warning engine's filter defaults (docs/WARNINGS.md, "Estimation"):
// simulated tracks at 15 Hz with Gaussian position noise (20 seeds each), run through
// warn::KinematicFilter, scored the way the engine uses the estimates.
//   Pedestrian (constant velocity, PSD q): false "moving" while standing 5 s; time to see a
//   walking start (1.4 m/s) and a stop; heading error while walking; share of time a 0.5 m/s
//   walker counts as moving. "Moving" = speed >= 0.3 m/s and v' Cov(v)^-1 v >= 9.21.
//   Vehicle (constant acceleration, jerk PSD q): |a| at constant 14 m/s, share of time that
//   acceleration would be used (|a| >= max(0.3, 2 sigma_a)), time to see a 3 m/s^2 brake.
// Prints a table; deterministic (seeded). Usage: warn_filter_study
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "warn/kinematics.h"
#include "warn/scenario_bench.h"

namespace w = p2cws::warn;

namespace {

constexpr int kSeeds = 20;

int64_t Tick(int k) { return static_cast<int64_t>(std::llround(k * 1e6 / 15)); }

double Mahalanobis2(const w::KinematicFilter::Estimate& e) {
  const cv::Matx22d& C = e.velocity_cov;
  const double det = C(0, 0) * C(1, 1) - C(0, 1) * C(1, 0);
  const cv::Point2d v = e.velocity_mps;
  return (C(1, 1) * v.x * v.x - (C(0, 1) + C(1, 0)) * v.x * v.y + C(0, 0) * v.y * v.y) / det;
}

bool Moving(const w::KinematicFilter::Estimate& e) {
  return p2cws::core::Norm(e.velocity_mps) >= 0.3 && Mahalanobis2(e) >= 9.21;
}

double Pct(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

void Pedestrian(double sigma, double q) {
  const cv::Matx22d R(sigma * sigma, 0, 0, sigma * sigma);
  int false_moving = 0, standing = 0;
  std::vector<double> start, stop, heading, slow;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    w::GaussianNoise g(seed);
    // Standing 0-5 s, walking north at 1.4 m/s 5-15 s, standing again after.
    w::KinematicFilter f(w::KinematicFilter::Model::kConstantVelocity, q, 0, {0, 0}, R, 2, 0);
    double t_start = -1, t_stop = -1;
    for (int k = 1; k < 400; ++k) {
      const double t = Tick(k) * 1e-6;
      const double y = t < 5 ? 0 : t < 15 ? 1.4 * (t - 5) : 14;
      f.PredictTo(Tick(k));
      f.UpdatePosition({sigma * g.Next(), y + sigma * g.Next()}, R);
      const auto e = f.EstimateAt(Tick(k));
      if (t > 1 && t < 5) {
        ++standing;
        false_moving += Moving(e);
      }
      if (t >= 5 && t_start < 0 && Moving(e)) t_start = t - 5;
      if (t > 8 && t < 15) {
        heading.push_back(std::abs(std::atan2(e.velocity_mps.x, e.velocity_mps.y)) * 57.2958);
      }
      if (t >= 15 && t_stop < 0 && !Moving(e)) t_stop = t - 15;
    }
    start.push_back(t_start < 0 ? 99 : t_start);
    stop.push_back(t_stop < 0 ? 99 : t_stop);
    // A 0.5 m/s walker: share of ticks after 3 s at which it counts as moving.
    w::KinematicFilter s(w::KinematicFilter::Model::kConstantVelocity, q, 0, {0, 0}, R, 2, 0);
    int moving = 0, n = 0;
    for (int k = 1; k < 300; ++k) {
      const double t = Tick(k) * 1e-6;
      s.PredictTo(Tick(k));
      s.UpdatePosition({sigma * g.Next(), 0.5 * t + sigma * g.Next()}, R);
      if (t > 3) {
        ++n;
        moving += Moving(s.EstimateAt(Tick(k)));
      }
    }
    slow.push_back(static_cast<double>(moving) / n);
  }
  std::printf("| %.2f | %.2f | %d / %d | %.2f / %.2f | %.2f / %.2f | %.1f / %.1f | %.0f %% |\n",
              sigma, q, false_moving, standing, Pct(start, 0.5), Pct(start, 1.0), Pct(stop, 0.5),
              Pct(stop, 1.0), Pct(heading, 0.5), Pct(heading, 0.99), 100 * Pct(slow, 0.0));
}

void Vehicle(double sigma, double q) {
  const cv::Matx22d R(sigma * sigma, 0, 0, sigma * sigma);
  std::vector<double> cruise, seen;
  int used = 0, n = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    w::GaussianNoise g(seed);
    w::KinematicFilter f(w::KinematicFilter::Model::kConstantAcceleration, q, 0, {0, 0}, R, 15, 3);
    double t_seen = -1;
    for (int k = 1; k < 250; ++k) {
      const double t = Tick(k) * 1e-6;
      const double x = t < 10 ? 14 * t : 140 + 14 * (t - 10) - 1.5 * (t - 10) * (t - 10);
      f.PredictTo(Tick(k));
      f.UpdatePosition({x + sigma * g.Next(), sigma * g.Next()}, R);
      const auto e = f.EstimateAt(Tick(k));
      const double a = e.accel_mps2.x, sa = std::sqrt(e.accel_cov(0, 0));
      const bool significant = std::abs(a) >= std::max(0.3, 2 * sa);
      if (t > 4 && t < 10) {
        cruise.push_back(std::abs(a));
        ++n;
        used += significant;
      }
      if (t >= 10 && t_seen < 0 && a < -1.5 && significant) t_seen = t - 10;
    }
    seen.push_back(t_seen < 0 ? 99 : t_seen);
  }
  std::printf("| %.2f | %.1f | %.2f / %.2f | %.1f %% | %.2f / %.2f |\n", sigma, q, Pct(cruise, 0.5),
              Pct(cruise, 0.99), 100.0 * used / n, Pct(seen, 0.5), Pct(seen, 1.0));
}

}  // namespace

int main() {
  std::printf(
      "Pedestrian (constant velocity), %d seeds\n\n| sigma m | q m^2/s^3 | false moving "
      "(ticks) | start seen s (median / max) | stop seen s (median / max) | heading error deg "
      "(median / p99) | 0.5 m/s walker moving (worst seed) |\n|---|---|---|---|---|---|---|\n",
      kSeeds);
  for (double s : {0.05, 0.15, 0.3}) {
    for (double q : {0.05, 0.1, 0.2, 0.5}) Pedestrian(s, q);
  }
  std::printf(
      "\nVehicle (constant acceleration), %d seeds\n\n| sigma m | q m^2/s^5 | cruise |a| m/s^2 "
      "(median / p99) | cruise a used | 3 m/s^2 brake seen s (median / max) |\n"
      "|---|---|---|---|---|\n",
      kSeeds);
  for (double s : {0.05, 0.3}) {
    for (double q : {0.3, 1.0, 4.0}) Vehicle(s, q);
  }
}
