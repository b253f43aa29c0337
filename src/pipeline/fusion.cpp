#include "pipeline/fusion.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "core/geometry2d.h"

namespace p2cws::pipeline {

std::vector<VehiclePair> PairVehicles(const std::vector<cv::Point2d>& camera_m,
                                      const std::vector<cv::Point2d>& report_m, double gate_m) {
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t i = 0; i < camera_m.size(); ++i) {
    const cv::Point2d& c = camera_m[i];
    if (!std::isfinite(c.x) || !std::isfinite(c.y)) continue;
    for (size_t j = 0; j < report_m.size(); ++j) {
      const double d = core::Hypot(c.x - report_m[j].x, c.y - report_m[j].y);
      if (d <= gate_m) pairs.emplace_back(d, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> cam_to_report(camera_m.size(), -1), report_used(report_m.size(), 0);
  for (const auto& [d, i, j] : pairs) {
    if (cam_to_report[i] >= 0 || report_used[j]) continue;
    cam_to_report[i] = static_cast<int>(j);
    report_used[j] = 1;
  }
  std::vector<VehiclePair> out;
  for (size_t i = 0; i < camera_m.size(); ++i)
    out.push_back({static_cast<int>(i), cam_to_report[i]});
  for (size_t j = 0; j < report_m.size(); ++j)
    if (!report_used[j]) out.push_back({-1, static_cast<int>(j)});
  return out;
}

}  // namespace p2cws::pipeline
