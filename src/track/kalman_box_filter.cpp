#include "track/kalman_box_filter.h"

#include <cmath>
#include <limits>

namespace p2cws::track {
namespace {
constexpr int kRates = 4;  // index of u' in the state

cv::Matx<double, 7, 1> Advance(cv::Matx<double, 7, 1> x, double dt) {
  for (int i = 0; i < 3; ++i) x(i) += dt * x(i + kRates);
  return x;
}
}  // namespace

KalmanBoxFilter::KalmanBoxFilter(const core::BoxTlwhPx& box, const KalmanBoxConfig& config)
    : config_(config) {
  const Measurement z = BoxToMeasurement(box);
  for (int i = 0; i < 4; ++i) x_(i) = z(i);
  P_ = Covariance::zeros();
  for (int i = 0; i < 7; ++i) P_(i, i) = i < kRates ? config.init_var : config.init_rate_var;
}

KalmanBoxFilter::Measurement KalmanBoxFilter::BoxToMeasurement(const core::BoxTlwhPx& b) {
  return {b.x + 0.5 * b.w, b.y + 0.5 * b.h, double(b.w) * b.h, double(b.w) / b.h};
}

core::BoxTlwhPx KalmanBoxFilter::StateToBox(const State& x) {
  if (!(x(2) > 0) || !(x(3) > 0)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan, nan};
  }
  const double w = std::sqrt(x(2) * x(3));
  const double h = x(2) / w;
  return {x(0) - 0.5 * w, x(1) - 0.5 * h, w, h};
}

void KalmanBoxFilter::Predict(double dt) {
  if (x_(2) + dt * x_(6) <= 0) x_(6) = 0;
  for (int i = 0; i < 3; ++i) x_(i) += dt * x_(i + kRates);
  // P <- F P F^T + Q, F = I + dt (e_0 e_4^T + e_1 e_5^T + e_2 e_6^T): add dt * rate rows to
  // the position rows, then dt * rate columns to the position columns.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 7; ++j) P_(i, j) += dt * P_(i + kRates, j);
  }
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 7; ++i) P_(i, j) += dt * P_(i, j + kRates);
  }
  for (int i = 0; i < kRates; ++i) P_(i, i) += config_.process_var * dt;
  P_(4, 4) += config_.process_rate_var * dt;
  P_(5, 5) += config_.process_rate_var * dt;
  P_(6, 6) += config_.process_area_rate_var * dt;
}

core::BoxTlwhPx KalmanBoxFilter::PredictBox(double dt) const {
  State x = x_;
  if (x(2) + dt * x(6) <= 0) x(6) = 0;
  return StateToBox(Advance(x, dt));
}

void KalmanBoxFilter::Update(const core::BoxTlwhPx& box) {
  const Measurement z = BoxToMeasurement(box);
  // H selects the first four state entries, so H P H^T and P H^T are blocks of P.
  const double r[4] = {config_.measurement_pos_var, config_.measurement_pos_var,
                       config_.measurement_shape_var, config_.measurement_shape_var};
  cv::Matx<double, 4, 4> s;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) s(i, j) = P_(i, j);
    s(i, i) += r[i];
  }
  const cv::Matx<double, 4, 4> s_inv = s.inv(cv::DECOMP_CHOLESKY);
  cv::Matx<double, 7, 4> k;  // K = P H^T S^-1
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 4; ++j) {
      double acc = 0;
      for (int m = 0; m < 4; ++m) acc += P_(i, m) * s_inv(m, j);
      k(i, j) = acc;
    }
  }
  double y[4];
  for (int i = 0; i < 4; ++i) y[i] = z(i) - x_(i);
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 4; ++j) x_(i) += k(i, j) * y[j];
  }
  // P <- (I - K H) P = P - K (H P); H P is the first four rows of P. Symmetrised, because the
  // subtraction leaves rounding asymmetry that would otherwise accumulate.
  Covariance kp = Covariance::zeros();
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 7; ++j) {
      double acc = 0;
      for (int m = 0; m < 4; ++m) acc += k(i, m) * P_(m, j);
      kp(i, j) = acc;
    }
  }
  for (int i = 0; i < 7; ++i) {
    for (int j = i; j < 7; ++j) {
      const double v = 0.5 * ((P_(i, j) - kp(i, j)) + (P_(j, i) - kp(j, i)));
      P_(i, j) = P_(j, i) = v;
    }
  }
}

}  // namespace p2cws::track
