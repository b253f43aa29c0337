#include "warn/routes.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/geometry2d.h"

namespace p2cws::warn {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kJoinGapM = 0.5;       // a successor starting closer than this continues the line
constexpr double kMinCurveDistM = 0.5;  // a_req's distance floor (a curve vertex right ahead)
constexpr int kBridgePoints = 8;        // samples of the curve bridging a junction
constexpr size_t kMaxRouteLanes = 8;

cv::Point2d Unit(const cv::Point2d& v) {
  const double n = core::Norm(v);
  return n > 0 ? v * (1 / n) : cv::Point2d(1, 0);
}

void Append(core::Polyline2d* line, const cv::Point2d& p) {
  if (line->empty() || core::Norm(p - line->back()) > 1e-6) line->push_back(p);
}

// Radius of the circle through a, b, c (infinity when they are collinear).
double Circumradius(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  const double area2 = std::abs(core::Cross(b - a, c - a));
  const double abc = core::Norm(b - a) * core::Norm(c - b) * core::Norm(a - c);
  return area2 > 1e-9 * std::max(1.0, abc) ? abc / (2 * area2) : kInf;
}

double SignedAngleDeg(const cv::Point2d& a, const cv::Point2d& b) {
  return std::atan2(core::Cross(a, b), a.dot(b)) * 180 / kPi;
}

}  // namespace

Route BuildRoute(const std::vector<Lane>& lanes, const std::vector<int>& lane_path,
                 const EngineConfig& c) {
  Route r;
  r.lanes = lane_path;
  std::vector<size_t> first_index, last_index;
  for (size_t i = 0; i < lane_path.size(); ++i) {
    const core::Polyline2d& cl = lanes[lane_path[i]].centerline_m;
    size_t from = 0;
    if (!r.line.empty()) {
      const cv::Point2d p0 = r.line.back();
      const double gap = core::Norm(cl.front() - p0);
      if (gap <= kJoinGapM) {
        from = 1;  // continue from the predecessor's end
      } else if (r.line.size() >= 2) {
        // Bridge the junction: a quadratic Bezier tangent to the predecessor's last segment and
        // the successor's first (its control point where the two tangent lines meet); a
        // straight chord when they do not meet ahead of both ends.
        const cv::Point2d t0 = Unit(p0 - r.line[r.line.size() - 2]);
        const cv::Point2d t2 = Unit(cl[1] - cl[0]);
        const cv::Point2d d = cl.front() - p0;
        const double det = core::Cross(t0, t2);
        if (std::abs(det) > 1e-6) {
          const double a = core::Cross(d, t2) / det, b = core::Cross(t0, d) / det;
          if (a > 0 && b > 0) {
            const cv::Point2d ctrl = p0 + a * t0;
            for (int k = 1; k < kBridgePoints; ++k) {
              const double u = static_cast<double>(k) / kBridgePoints;
              Append(&r.line, (1 - u) * (1 - u) * p0 + 2 * u * (1 - u) * ctrl + u * u * cl.front());
            }
          }
        }
      }
    }
    first_index.push_back(from == 1 ? r.line.size() - 1 : r.line.size());
    for (size_t k = from; k < cl.size(); ++k) Append(&r.line, cl[k]);
    last_index.push_back(r.line.size() - 1);
    if (i + 1 < lane_path.size() && lanes[lane_path[i]].next.size() >= 2) {
      if (r.branches++ == 0) r.prior = 1.0 / static_cast<double>(lanes[lane_path[i]].next.size());
    }
  }
  r.vertex_s.assign(r.line.size(), 0);
  for (size_t k = 1; k < r.line.size(); ++k) {
    r.vertex_s[k] = r.vertex_s[k - 1] + core::Norm(r.line[k] - r.line[k - 1]);
  }
  for (size_t i = 0; i < lane_path.size(); ++i) {
    r.lane_start_s.push_back(r.vertex_s[first_index[i]]);
    r.lane_end_s.push_back(r.vertex_s[last_index[i]]);
  }
  r.vertex_vmax.assign(r.line.size(), kInf);
  for (size_t k = 1; k + 1 < r.line.size(); ++k) {
    const cv::Point2d a = core::PointAtArcLength(r.line, r.vertex_s[k] - c.curve_probe_m);
    const cv::Point2d b = core::PointAtArcLength(r.line, r.vertex_s[k] + c.curve_probe_m);
    const double radius = Circumradius(a, r.line[k], b);
    if (std::isfinite(radius)) r.vertex_vmax[k] = std::sqrt(c.lateral_accel_mps2 * radius);
  }
  return r;
}

std::vector<Route> RoutesFrom(const std::vector<Lane>& lanes, int base, double from_s,
                              double min_length_m, const EngineConfig& c, size_t max_routes) {
  std::vector<Route> out;
  std::vector<int> path;
  std::function<void(int, double)> walk = [&](int lane, double length) {
    if (out.size() >= max_routes) return;
    path.push_back(lane);
    const Lane& l = lanes[lane];
    length += core::PolylineLength(l.centerline_m) - (path.size() == 1 ? from_s : 0.0);
    if (l.next.empty() || length >= min_length_m || path.size() >= kMaxRouteLanes) {
      out.push_back(BuildRoute(lanes, path, c));
    } else {
      for (const std::string& id : l.next) {
        for (size_t j = 0; j < lanes.size(); ++j) {
          if (lanes[j].id == id) walk(static_cast<int>(j), length);
        }
      }
    }
    path.pop_back();
  };
  walk(base, 0.0);
  return out;
}

double RouteTurnDeg(const Route& r, double s) {
  if (r.line.size() < 2) return 0;
  cv::Point2d t0;
  core::PointAtArcLength(r.line, s, &t0);
  const cv::Point2d t1 = Unit(r.line.back() - r.line[r.line.size() - 2]);
  return SignedAngleDeg(t0, t1);
}

Maneuver ManeuverOf(double turn_deg, const EngineConfig& c) {
  if (turn_deg >= c.maneuver_turn_deg) return Maneuver::kLeft;
  if (turn_deg <= -c.maneuver_turn_deg) return Maneuver::kRight;
  return Maneuver::kStraight;
}

double CurveSpeedLikelihood(const Route& r, double s, double v, const EngineConfig& c,
                            double* a_req_out) {
  double a_req = 0;
  for (size_t k = 0; k < r.vertex_s.size(); ++k) {
    const double at = r.vertex_s[k] - c.curve_probe_m;  // where the curve may begin
    if (at <= s || r.vertex_vmax[k] >= v) continue;
    const double d = std::max(kMinCurveDistM, at - s);
    a_req = std::max(a_req, (v * v - r.vertex_vmax[k] * r.vertex_vmax[k]) / (2 * d));
  }
  if (a_req_out) *a_req_out = a_req;
  if (a_req <= c.turn_decel_mps2) return 1;
  if (a_req >= c.turn_decel_max_mps2) return c.implausible_likelihood;
  const double u = (a_req - c.turn_decel_mps2) / (c.turn_decel_max_mps2 - c.turn_decel_mps2);
  return 1 + u * (c.implausible_likelihood - 1);
}

double RouteWeight(const Route& r, double s, Maneuver m, const VehicleEvidence& ev,
                   const EngineConfig& c) {
  double w = r.prior * CurveSpeedLikelihood(r, s, ev.speed_mps, c);
  const int side = m == Maneuver::kLeft ? 1 : m == Maneuver::kRight ? -1 : 0;
  if (ev.indicator) {
    const int shown = *ev.indicator == Indicator::kLeft    ? 1
                      : *ev.indicator == Indicator::kRight ? -1
                                                           : 0;
    if (side == 0) {
      w *= shown == 0 ? 1 - 2 * c.indicator_false : c.indicator_false;
    } else {
      w *= shown == side ? c.indicator_hit
           : shown == 0  ? std::max(0.0, 1 - c.indicator_hit - c.indicator_false)
                         : c.indicator_false;
    }
  }
  if (ev.yaw_rate_dps && std::abs(*ev.yaw_rate_dps) >= c.yaw_rate_min_dps && side != 0 &&
      (*ev.yaw_rate_dps > 0) == (side > 0)) {
    w *= c.yaw_rate_factor;
  }
  if (ev.accel_mps2 < 0 && side != 0) w *= c.decel_turn_factor;
  if (side != 0 && side * ev.lateral_m >= c.lateral_offset_m) w *= c.lateral_offset_factor;
  return w;
}

Trajectory PredictVehicleOnRoute(const VehicleMotion& m, const Route& r,
                                 std::optional<double> stop_s, const EngineConfig& c) {
  Trajectory traj;
  traj.step_s = c.step_s;
  const int n = static_cast<int>(std::floor(c.horizon_s / c.step_s + 1e-9));
  traj.points.reserve(n + 1);
  const core::PolylineProjection pr = core::ProjectOntoPolyline(r.line, m.position_m);
  const double lateral = pr.lateral;
  // The curve vertices (finite speed limits), in arc-length order.
  std::vector<std::pair<double, double>> limits;
  for (size_t k = 0; k < r.vertex_s.size(); ++k) {
    if (std::isfinite(r.vertex_vmax[k])) {
      limits.emplace_back(r.vertex_s[k] - c.curve_probe_m, r.vertex_vmax[k]);
    }
  }
  auto limit_at = [&](double s) {
    double best2 = kInf;
    for (const auto& [sj, vj] : limits) {
      if (sj < s) continue;
      const double brake2 = 2 * c.turn_decel_mps2 * (sj - s);
      if (brake2 >= best2) break;  // every later vertex is farther
      best2 = std::min(best2, vj * vj + brake2);
    }
    if (stop_s) best2 = std::min(best2, 2 * c.signal_decel_mps2 * std::max(0.0, *stop_s - s));
    return std::sqrt(best2);
  };
  constexpr int kSub = 5;
  const double dts = c.step_s / kSub;
  const double up = std::max(kExitAccelMps2, m.accel_mps2);
  double s = pr.s, v = m.speed_mps;
  for (int k = 0; k <= n; ++k) {
    cv::Point2d tangent;
    const cv::Point2d on_line = core::PointAtArcLength(r.line, s, &tangent);
    TrajectoryPoint p;
    p.position_m = on_line + lateral * cv::Point2d(-tangent.y, tangent.x);
    p.heading = tangent;
    p.speed_mps = v;
    traj.points.push_back(p);
    if (v <= 0 && k > 0 && traj.rest_from < 0) traj.rest_from = k;
    for (int i = 0; i < kSub; ++i) {
      const double t = k * c.step_s + (i + 1) * dts;
      const double free = m.accel_mps2 < 0
                              ? std::max(0.0, m.speed_mps + m.accel_mps2 * t)
                              : m.speed_mps + m.accel_mps2 * std::min(t, c.max_accel_duration_s);
      const double target = std::min(free, limit_at(s));
      const double next = target < v ? std::max(target, v - c.max_decel_mps2 * dts)
                                     : std::min(target, v + up * dts);
      s += 0.5 * (v + next) * dts;
      v = next;
      if (stop_s && s >= *stop_s) {
        s = std::max(pr.s, *stop_s);
        v = 0;
      }
      if (v < 1e-3 && (m.accel_mps2 < 0 || stop_s)) v = 0;
    }
  }
  return traj;
}

}  // namespace p2cws::warn
