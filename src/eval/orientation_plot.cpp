#include "eval/orientation_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "orientation/orientation.h"

namespace p2cws::eval {
namespace {

const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225), kBar(180, 119, 31), kRef(60, 60, 200);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A plot area with linear axes; draws frame, ticks and labels.
class Canvas {
 public:
  Canvas(const OrientationPlotConfig& c, double x0, double x1, double y0, double y1)
      : img_(c.height_px, c.width_px, CV_8UC3, cv::Scalar(255, 255, 255)),
        x0_(x0),
        x1_(x1),
        y0_(y0),
        y1_(y1) {
    area_ = cv::Rect(80, 50, c.width_px - 110, c.height_px - 110);
  }
  cv::Point P(double x, double y) const {
    const double u = area_.x + (x - x0_) / (x1_ - x0_) * area_.width;
    const double v = area_.y + area_.height - (y - y0_) / (y1_ - y0_) * area_.height;
    return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
  }
  // Ticks every xstep from xtick0 (default: the left edge) and every ystep from the bottom.
  void Axes(const std::string& title, const std::string& xl, const std::string& yl, double xstep,
            double ystep, double xtick0 = std::nan("")) {
    if (std::isnan(xtick0)) xtick0 = x0_;
    for (double y = y0_; y <= y1_ + 1e-9; y += ystep) {
      cv::line(img_, P(x0_, y), P(x1_, y), kGrid, 1);
      Text(Num(y), P(x0_, y) + cv::Point(-8, 4), 0.4, true);
    }
    for (double x = xtick0; x <= x1_ + 1e-9; x += xstep) {
      cv::line(img_, P(x, y0_), P(x, y0_) + cv::Point(0, 5), kInk, 1);
      Text(Num(x), P(x, y0_) + cv::Point(-10, 20), 0.4, false);
    }
    cv::rectangle(img_, area_, kInk, 1);
    Text(title, {area_.x, 30}, 0.55, false);
    Text(xl, {area_.x + area_.width / 2 - 60, img_.rows - 15}, 0.45, false);
    cv::Mat rotated;
    cv::Mat label(24, 240, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, yl, {2, 17}, kFont, 0.45, kInk, 1, cv::LINE_AA);
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int top = std::max(0, area_.y + area_.height / 2 - rotated.rows / 2);
    if (top + rotated.rows <= img_.rows)
      rotated.copyTo(img_(cv::Rect(4, top, rotated.cols, rotated.rows)));
  }
  void Bar(double xa, double xb, double h) {
    if (h <= 0) return;
    cv::rectangle(img_, cv::Rect(P(xa, h), P(xb, y0_)), kBar, cv::FILLED);
    cv::rectangle(img_, cv::Rect(P(xa, h), P(xb, y0_)), cv::Scalar(255, 255, 255), 1);
  }
  void Text(const std::string& t, cv::Point at, double scale, bool right_align) {
    if (right_align) {
      int base = 0;
      const cv::Size s = cv::getTextSize(t, kFont, scale, 1, &base);
      at.x -= s.width;
    }
    cv::putText(img_, t, at, kFont, scale, kInk, 1, cv::LINE_AA);
  }
  cv::Mat& Image() { return img_; }
  void Save(const std::string& path) const {
    bool ok = false;
    try {
      ok = cv::imwrite(path, img_);
    } catch (const cv::Exception& e) {
      throw core::Error("plot: cannot write '" + path + "': " + e.msg);
    }
    if (!ok) throw core::Error("plot: cannot write '" + path + "'");
  }
  static std::string Num(double v) {
    char b[32];
    if (std::fabs(v - std::round(v)) < 1e-6)
      std::snprintf(b, sizeof b, "%.0f", v);
    else
      std::snprintf(b, sizeof b, "%.1f", v);
    return b;
  }

 private:
  cv::Mat img_;
  cv::Rect area_;
  double x0_, x1_, y0_, y1_;
};

// A "nice" tick step for a range (1, 2, 5 x 10^k) giving about `n` ticks.
double NiceStep(double range, int n) {
  if (!(range > 0)) return 1;
  const double raw = range / n, p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

std::vector<double> Finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v) {
    if (std::isfinite(x)) out.push_back(x);
  }
  return out;
}

std::string WithCounts(const std::string& title, size_t shown, size_t total) {
  std::string t = title + "  (n=" + std::to_string(shown);
  if (shown != total) {
    t += ", " + std::to_string(total - shown) + (total - shown == 1 ? " miss" : " misses") +
         " not shown";
  }
  return t + ")";
}

}  // namespace

void WriteErrorHistogramPng(const std::vector<double>& errors_deg, const std::string& title,
                            const OrientationPlotConfig& c, const std::string& path) {
  const auto e = Finite(errors_deg);
  const double w = c.error_bin_deg > 0 ? c.error_bin_deg : 5;
  const int bins = static_cast<int>(std::ceil(180.0 / w));
  std::vector<int> count(bins, 0);
  for (double x : e) ++count[std::min(bins - 1, static_cast<int>(x / w))];
  const int top = std::max(1, *std::max_element(count.begin(), count.end()));
  const double ystep = NiceStep(top, 5), ymax = std::ceil(top / ystep) * ystep;
  Canvas canvas(c, 0, 180, 0, ymax);
  canvas.Axes(WithCounts(title, e.size(), errors_deg.size()), "absolute error (deg)", "people",
              22.5, ystep);
  for (int b = 0; b < bins; ++b) canvas.Bar(b * w, std::min(180.0, (b + 1) * w), count[b]);
  for (double t : {22.5, 45.0}) {
    cv::line(canvas.Image(), canvas.P(t, 0), canvas.P(t, ymax), kRef, 1, cv::LINE_AA);
  }
  canvas.Save(path);
}

void WriteErrorPerAnglePng(const std::vector<double>& truth_deg,
                           const std::vector<double>& errors_deg, const std::string& title,
                           const OrientationPlotConfig& c, const std::string& path) {
  const double w = c.angle_bin_deg > 0 ? c.angle_bin_deg : 10;
  const int bins = std::max(1, static_cast<int>(std::lround(360.0 / w)));
  std::vector<double> sum(bins, 0.0);
  size_t shown = 0;
  for (size_t i = 0; i < truth_deg.size() && i < errors_deg.size(); ++i) {
    if (!std::isfinite(errors_deg[i]) || !std::isfinite(truth_deg[i])) continue;
    // Bins centred on multiples of w: [k w - w/2, k w + w/2).
    const int b =
        static_cast<int>(std::floor(orientation::WrapDeg(truth_deg[i] + w / 2) / w)) % bins;
    sum[b] += errors_deg[i];
    ++shown;
  }
  const double top = std::max(1.0, *std::max_element(sum.begin(), sum.end()));
  const double ystep = NiceStep(top, 5), ymax = std::ceil(top / ystep) * ystep;
  Canvas canvas(c, -w / 2, 360 - w / 2, 0, ymax);
  canvas.Axes(WithCounts(title, shown, truth_deg.size()), "ground-truth angle (deg, bin centres)",
              "sum of absolute errors (deg)", 360.0 / 8, ystep, 0.0);
  for (int b = 0; b < bins; ++b)
    canvas.Bar(b * w - w / 2 + w * 0.1, b * w + w / 2 - w * 0.1, sum[b]);
  canvas.Save(path);
}

void WriteEstimateScatterPng(const std::vector<double>& truth_deg,
                             const std::vector<double>& estimate_deg, const std::string& title,
                             const OrientationPlotConfig& c, const std::string& path) {
  Canvas canvas(c, 0, 360, 0, 360);
  size_t shown = 0;
  for (size_t i = 0; i < truth_deg.size() && i < estimate_deg.size(); ++i) {
    if (std::isfinite(estimate_deg[i]) && std::isfinite(truth_deg[i])) ++shown;
  }
  canvas.Axes(WithCounts(title, shown, truth_deg.size()), "ground truth (deg)", "estimate (deg)",
              45, 45);
  cv::line(canvas.Image(), canvas.P(0, 0), canvas.P(360, 360), kRef, 1, cv::LINE_AA);
  for (size_t i = 0; i < truth_deg.size() && i < estimate_deg.size(); ++i) {
    if (!std::isfinite(estimate_deg[i]) || !std::isfinite(truth_deg[i])) continue;
    cv::circle(canvas.Image(),
               canvas.P(orientation::WrapDeg(truth_deg[i]), orientation::WrapDeg(estimate_deg[i])),
               4, kBar, cv::FILLED, cv::LINE_AA);
  }
  canvas.Save(path);
}

}  // namespace p2cws::eval
