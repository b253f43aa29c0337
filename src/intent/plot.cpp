#include "intent/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/geometry2d.h"

namespace p2cws::intent {
namespace {

// Okabe-Ito palette (BGR).
const cv::Scalar kPalette[] = {{178, 114, 0},  {0, 94, 213},   {115, 158, 0}, {167, 121, 204},
                               {233, 180, 86}, {66, 228, 240}, {0, 159, 230}, {60, 60, 60}};

void DashedLine(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& c, int thick) {
  const double len = core::Hypot(b.x - a.x, b.y - a.y);
  const double dash = 10, gap = 7;
  for (double s = 0; s < len; s += dash + gap) {
    const double e = std::min(len, s + dash);
    cv::Point p(a.x + (b.x - a.x) * s / len, a.y + (b.y - a.y) * s / len);
    cv::Point q(a.x + (b.x - a.x) * e / len, a.y + (b.y - a.y) * e / len);
    cv::line(img, p, q, c, thick, cv::LINE_AA);
  }
}

}  // namespace

void WriteLinePlot(const std::string& path, const PlotSpec& spec,
                   const std::vector<PlotSeries>& series) {
  cv::Mat img(spec.height_px, spec.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 230, top = 50, bottom = 70;
  const int pw = spec.width_px - left - right, ph = spec.height_px - top - bottom;
  double x_min = 1e300, x_max = -1e300;
  for (const auto& s : series)
    for (double x : s.x) {
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
    }
  if (!(x_max > x_min)) {
    x_min = 0;
    x_max = 1;
  }
  auto px = [&](double x, double y) {
    const double fx = (x - x_min) / (x_max - x_min),
                 fy = (y - spec.y_min) / (spec.y_max - spec.y_min);
    return cv::Point(left + static_cast<int>(fx * pw), top + ph - static_cast<int>(fy * ph));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar ink(30, 30, 30), grid(225, 225, 225);
  // Grid and ticks: y at multiples of a round step (0.05 / 0.1 / 0.2 ...), x at the data's
  // distinct x values.
  char buf[32];
  const double span = spec.y_max - spec.y_min;
  double step = std::pow(10.0, std::floor(std::log10(span)));
  if (span / step < 2)
    step /= 5;
  else if (span / step < 5)
    step /= 2;
  for (double y = std::ceil(spec.y_min / step - 1e-9) * step; y <= spec.y_max + 1e-9; y += step) {
    cv::line(img, px(x_min, y), px(x_max, y), grid, 1);
    std::snprintf(buf, sizeof(buf), "%.2f", y);
    cv::putText(img, buf, px(x_min, y) + cv::Point(-60, 5), font, 0.45, ink, 1, cv::LINE_AA);
  }
  std::vector<double> xs;
  for (const auto& s : series) xs.insert(xs.end(), s.x.begin(), s.x.end());
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  for (double x : xs) {
    cv::line(img, px(x, spec.y_min), px(x, spec.y_max), grid, 1);
    std::snprintf(buf, sizeof(buf), "%g", x);
    cv::putText(img, buf, px(x, spec.y_min) + cv::Point(-10, 22), font, 0.5, ink, 1, cv::LINE_AA);
  }
  cv::rectangle(img, px(x_min, spec.y_max), px(x_max, spec.y_min), ink, 1);
  cv::putText(img, spec.title, {left + 90, top - 18}, font, 0.65, ink, 1, cv::LINE_AA);
  cv::putText(img, spec.x_label, {left + pw / 2 - 60, spec.height_px - 20}, font, 0.55, ink, 1,
              cv::LINE_AA);
  cv::putText(img, spec.y_label, {8, top - 18}, font, 0.5, ink, 1, cv::LINE_AA);

  int legend_y = top + 10;
  for (const auto& s : series) {
    const cv::Scalar base = kPalette[s.color_index % (sizeof(kPalette) / sizeof(kPalette[0]))];
    // Baselines: the series colour washed out towards grey.
    const cv::Scalar c = s.thin ? 0.45 * base + 0.55 * cv::Scalar(190, 190, 190) : base;
    const int thick = s.thin ? 1 : 2;
    for (size_t i = 0; i + 1 < s.x.size(); ++i) {
      if (std::isnan(s.y[i]) || std::isnan(s.y[i + 1])) continue;
      const cv::Point a = px(s.x[i], s.y[i]), b = px(s.x[i + 1], s.y[i + 1]);
      if (s.dashed)
        DashedLine(img, a, b, c, thick);
      else
        cv::line(img, a, b, c, thick, cv::LINE_AA);
    }
    for (size_t i = 0; i < s.x.size(); ++i)
      if (!std::isnan(s.y[i]) && !s.thin)
        cv::circle(img, px(s.x[i], s.y[i]), 4, c, -1, cv::LINE_AA);
    const cv::Point l0(left + pw + 15, legend_y), l1(left + pw + 55, legend_y);
    if (s.dashed)
      DashedLine(img, l0, l1, c, thick);
    else
      cv::line(img, l0, l1, c, thick, cv::LINE_AA);
    cv::putText(img, s.label, l1 + cv::Point(8, 5), font, 0.45, ink, 1, cv::LINE_AA);
    legend_y += 22;
  }
  if (!cv::imwrite(path, img)) throw core::Error(path + ": cannot write PNG");
}

}  // namespace p2cws::intent
