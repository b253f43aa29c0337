#include "warn/conflict.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/geometry2d.h"

namespace p2cws::warn {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

double DistancePointFootprint(const cv::Point2d& p, const Footprint& f) {
  // In the footprint's frame: u along the heading, w across.
  const cv::Point2d d = p - f.center_m;
  const double u = d.dot(f.heading);
  const double w = core::Cross(f.heading, d);
  const double du = std::max(0.0, std::abs(u) - f.length_m / 2);
  const double dw = std::max(0.0, std::abs(w) - f.width_m / 2);
  return core::Hypot(du, dw);
}

double GapDiskFootprint(const cv::Point2d& center, double radius_m, const Footprint& f) {
  return std::max(0.0, DistancePointFootprint(center, f) - radius_m);
}

PairAssessment AssessPair(const Trajectory& ped, const Trajectory& veh, double length_m,
                          double width_m, const EngineConfig& c) {
  PairAssessment a;
  const size_t n = std::min(ped.points.size(), veh.points.size());
  if (n == 0) return a;
  const double dt = veh.step_s, r = c.pedestrian_radius_m;
  std::vector<Footprint> fp(n);
  double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
  for (size_t k = 0; k < n; ++k) {
    fp[k] = {veh.points[k].position_m, veh.points[k].heading, length_m, width_m};
    x0 = std::min(x0, fp[k].center_m.x);
    x1 = std::max(x1, fp[k].center_m.x);
    y0 = std::min(y0, fp[k].center_m.y);
    y1 = std::max(y1, fp[k].center_m.y);
  }

  // Distance at equal times.
  double min_gap = kInf;
  int min_k = 0, first = -1;
  for (size_t k = 0; k < n; ++k) {
    const double gap = GapDiskFootprint(ped.points[k].position_m, r, fp[k]);
    if (gap < min_gap) {
      min_gap = gap;
      min_k = static_cast<int>(k);
    }
    const bool at_rest = veh.rest_from >= 0 && static_cast<int>(k) >= veh.rest_from;
    const double threshold = at_rest ? std::max(c.sep_m, c.stop_margin_m) : c.sep_m;
    if (first < 0 && gap < threshold) first = static_cast<int>(k);
  }
  a.min_distance_m = min_gap;

  // Post-encroachment time at equal positions: for each pedestrian sample the interval during
  // which the footprint (inflated by the disk radius) covers it. Only gaps up to pet_clear_s
  // matter, so the vehicle samples are searched within that many steps of the pedestrian's
  // (exact for every gap in the window: an interval reaching into it has its near end in it).
  const double reach = 0.5 * core::Hypot(length_m, width_m) + r;
  const double reach2 = reach * reach;
  const int window = static_cast<int>(std::ceil(c.pet_clear_s / dt)) + 1;
  double best_pet = kInf;
  int best_j = -1, best_in = -1;
  for (size_t j = 0; j < n; ++j) {
    const cv::Point2d& p = ped.points[j].position_m;
    if (p.x < x0 - reach || p.x > x1 + reach || p.y < y0 - reach || p.y > y1 + reach) continue;
    const int jj = static_cast<int>(j);
    int in = -1, out = -1;
    const int k0 = std::max(0, jj - window), k1 = std::min(static_cast<int>(n) - 1, jj + window);
    for (int k = k0; k <= k1; ++k) {
      const cv::Point2d d = p - fp[k].center_m;
      if (d.dot(d) > reach2) continue;  // cannot touch: beyond the half diagonal + radius
      if (DistancePointFootprint(p, fp[k]) <= r) {
        if (in < 0) in = k;
        out = k;
      }
    }
    if (in < 0) continue;
    const double gap_s = jj < in ? (in - jj) * dt : jj > out ? (jj - out) * dt : 0.0;
    if (gap_s < best_pet) {
      best_pet = gap_s;
      best_j = jj;
      best_in = in;
    }
  }
  if (best_j >= 0) a.pet_s = best_pet;

  a.conflict = first >= 0 || best_pet < c.pet_serious_s;
  a.hold = a.conflict || min_gap < c.sep_clear_m || best_pet < c.pet_clear_s;
  int k_ped = -1, k_veh = -1;
  if (first >= 0) {
    k_ped = k_veh = first;
  } else if (best_j >= 0 && (best_pet < c.pet_clear_s || min_gap >= c.sep_clear_m)) {
    k_ped = best_j;
    k_veh = best_in;
  } else if (min_gap < c.sep_clear_m) {
    k_ped = k_veh = min_k;
  }
  if (k_ped >= 0) {
    a.has_candidate = true;
    a.conflict_time_s = k_veh * dt;
    a.conflict_point_m = ped.points[k_ped].position_m;
    a.vehicle_at_conflict_m = veh.points[k_veh].position_m;
  }
  return a;
}

Level LevelFor(double ttc_s, double speed_mps, const EngineConfig& c) {
  if (ttc_s <= ImminentTimeS(c, speed_mps)) return Level::kImminent;
  if (ttc_s <= WarningTimeS(c, speed_mps)) return Level::kWarning;
  if (ttc_s <= c.advisory_s) return Level::kAdvisory;
  return Level::kNone;
}

}  // namespace p2cws::warn
