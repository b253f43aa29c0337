#include "warn/engine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <tuple>

#include "core/error.h"
#include "core/geo.h"
#include "core/lane_graph.h"
#include "warn/routes.h"

namespace p2cws::warn {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Slack when comparing a tick time with the re-issue schedule: tick times rounded to whole
// microseconds (e.g. 15 Hz) must not push an update to the next tick.
constexpr int64_t kScheduleSlackUs = 1000;

bool Finite(const cv::Point2d& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

cv::Point2d Unit(const cv::Point2d& v) {
  const double n = core::Norm(v);
  return n > 0 ? v * (1 / n) : cv::Point2d(0, 0);
}

// Major axis (unit) of a point set's second moments.
cv::Point2d PrincipalAxis(const std::vector<cv::Point2d>& pts) {
  const cv::Point2d m = core::VertexMean(pts);
  double sxx = 0, syy = 0, sxy = 0;
  for (const auto& p : pts) {
    const cv::Point2d d = p - m;
    sxx += d.x * d.x;
    syy += d.y * d.y;
    sxy += d.x * d.y;
  }
  const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
  return {std::cos(angle), std::sin(angle)};
}

cv::Point2d ClosestPointOnPolygon(const cv::Point2d& p, const core::Polygon2d& poly) {
  cv::Point2d best = poly.front();
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const cv::Point2d a = poly[i], ab = poly[(i + 1) % n] - poly[i];
    const double len2 = ab.dot(ab);
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const cv::Point2d q = a + t * ab;
    const double d = core::Norm(p - q);
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

// The probability of the horizon nearest to `horizon_s`.
std::optional<double> SelectPCross(const std::vector<CrossingProbability>& ps, double horizon_s) {
  std::optional<double> p;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : ps) {
    const double d = std::abs(c.horizon_s - horizon_s);
    if (d < best) {
      best = d;
      p = c.p;
    }
  }
  return p;
}

// v' C v and v' C^-1 v for a 2x2 covariance C.
double Quadratic(const cv::Point2d& v, const cv::Matx22d& C) {
  return C(0, 0) * v.x * v.x + (C(0, 1) + C(1, 0)) * v.x * v.y + C(1, 1) * v.y * v.y;
}
double SquaredMahalanobis(const cv::Point2d& v, const cv::Matx22d& C) {
  const double det = C(0, 0) * C(1, 1) - C(0, 1) * C(1, 0);
  if (det <= 0) return std::numeric_limits<double>::infinity();
  const cv::Matx22d inv(C(1, 1) / det, -C(0, 1) / det, -C(1, 0) / det, C(0, 0) / det);
  return Quadratic(v, inv);
}

// The estimated acceleration along `heading`, used only when significant (|a| >=
// accel_deadband_mps2 and >= accel_sigmas of its sigma), clamped to [-max_decel, max_accel].
double AlongTrackAccel(const KinematicFilter::Estimate& est, const cv::Point2d& heading,
                       const EngineConfig& c) {
  double a = est.accel_mps2.dot(heading);
  const double a_sigma = std::sqrt(std::max(0.0, Quadratic(heading, est.accel_cov)));
  if (std::abs(a) < std::max(c.accel_deadband_mps2, c.accel_sigmas * a_sigma)) a = 0;
  return std::clamp(a, -c.max_decel_mps2, c.max_accel_mps2);
}

bool ValidCov(const cv::Matx22d& c) {
  for (double v : c.val) {
    if (!std::isfinite(v)) return false;
  }
  return c(0, 0) > 0 && c(1, 1) > 0 && std::abs(c(0, 1) - c(1, 0)) <= 1e-9 * (c(0, 0) + c(1, 1)) &&
         c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0) > 0;
}

}  // namespace

void ValidateSiteGeometry(const SiteGeometry& site, const std::string& where) {
  auto polygons = [&](const auto& items, const char* kind) {
    std::set<std::string> ids;
    for (size_t i = 0; i < items.size(); ++i) {
      const std::string at = where + "." + kind + "[" + std::to_string(i) + "]";
      if (items[i].id.empty()) throw core::Error(at + ".id: must not be empty");
      if (!ids.insert(items[i].id).second) {
        throw core::Error(at + ".id: '" + items[i].id + "' is used twice");
      }
      const std::string problem = core::PolygonProblem(items[i].polygon_m);
      if (!problem.empty()) {
        throw core::Error(at + ".polygon_m ('" + items[i].id + "'): polygon " + problem);
      }
    }
  };
  polygons(site.crosswalks, "crosswalks");
  polygons(site.roads, "roads");
  std::set<std::string> ids;
  for (size_t i = 0; i < site.lanes.size(); ++i) {
    const Lane& lane = site.lanes[i];
    const std::string at = where + ".lanes[" + std::to_string(i) + "]";
    if (lane.id.empty()) throw core::Error(at + ".id: must not be empty");
    if (!ids.insert(lane.id).second) throw core::Error(at + ".id: '" + lane.id + "' is used twice");
    if (lane.centerline_m.size() < 2) {
      throw core::Error(at + ".centerline_m ('" + lane.id + "'): needs at least 2 points");
    }
    for (size_t k = 0; k < lane.centerline_m.size(); ++k) {
      if (!Finite(lane.centerline_m[k])) {
        throw core::Error(at + ".centerline_m[" + std::to_string(k) + "]: not finite");
      }
      if (k > 0 && lane.centerline_m[k] == lane.centerline_m[k - 1]) {
        throw core::Error(at + ".centerline_m[" + std::to_string(k) +
                          "]: repeats the previous point");
      }
    }
    if (!std::isfinite(lane.width_m) || lane.width_m <= 0 || lane.width_m > 20) {
      throw core::Error(at + ".width_m ('" + lane.id + "'): must be in (0, 20] metres");
    }
  }
  if (const auto p = FindLaneGraphProblem(site))
    throw core::Error(where + "." + p->key + ": " + p->what);
}

std::optional<SiteProblem> FindLaneGraphProblem(const SiteGeometry& site) {
  std::set<int> defined;
  if (site.signal_groups) defined.insert(site.signal_groups->begin(), site.signal_groups->end());
  auto group_problem = [&](const std::optional<int>& g, const std::string& key,
                           const std::string& id) -> std::optional<SiteProblem> {
    if (!g) return std::nullopt;
    if (*g < 0 || *g > 255) {
      return SiteProblem{key, std::to_string(*g) + " is outside 0..255 (SignalGroupID)"};
    }
    if (site.signal_groups && !defined.count(*g)) {
      return SiteProblem{key, "'" + id + "' uses signal group " + std::to_string(*g) +
                                  ", which `signals` does not define"};
    }
    return std::nullopt;
  };
  std::vector<core::LaneGraphNode> nodes;
  for (size_t i = 0; i < site.lanes.size(); ++i) {
    const Lane& lane = site.lanes[i];
    const std::string at = "lanes[" + std::to_string(i) + "]";
    if (lane.centerline_m.empty()) continue;  // ValidateSiteGeometry reports it
    nodes.push_back({lane.id, lane.next, lane.centerline_m.front(), lane.centerline_m.back()});
    if (auto p = group_problem(lane.signal_group, at + ".signal_group", lane.id)) return p;
    if (!lane.stop_line_m.empty()) {
      const auto& sl = lane.stop_line_m;
      if (sl.size() != 2)
        return SiteProblem{at + ".stop_line_m", "expected two points [[x, y], [x, y]]"};
      if (!Finite(sl[0]) || !Finite(sl[1])) return SiteProblem{at + ".stop_line_m", "not finite"};
      if (core::Norm(sl[1] - sl[0]) < 0.1) {
        return SiteProblem{at + ".stop_line_m", "the two points are less than 0.1 m apart"};
      }
      const auto pr = core::ProjectOntoPolyline(lane.centerline_m, 0.5 * (sl[0] + sl[1]));
      if (core::Norm(0.5 * (sl[0] + sl[1]) - pr.point) > lane.width_m) {
        return SiteProblem{at + ".stop_line_m", "its middle is more than a lane width (" +
                                                    std::to_string(lane.width_m) +
                                                    " m) from lane '" + lane.id + "'"};
      }
    }
  }
  if (nodes.size() == site.lanes.size()) {
    if (const auto p = core::CheckLaneGraph(nodes)) {
      return SiteProblem{"lanes[" + std::to_string(p->lane) + "]." + p->key, p->what};
    }
  }
  for (size_t i = 0; i < site.crosswalks.size(); ++i) {
    if (auto p = group_problem(site.crosswalks[i].signal_group,
                               "crosswalks[" + std::to_string(i) + "].signal_group",
                               site.crosswalks[i].id)) {
      return p;
    }
  }
  return std::nullopt;
}

WarningEngine::WarningEngine(SiteGeometry site, EngineConfig config)
    : site_(std::move(site)), config_(config), next_conflict_id_(config.first_conflict_id) {
  ValidateSiteGeometry(site_, "site");
  ValidateEngineConfig(config_, "warnings");
  // Crossing direction of each crosswalk: across the nearest lane (the traffic it crosses),
  // else across the nearest road's long axis, else the crosswalk's own long axis.
  for (const Crosswalk& cw : site_.crosswalks) {
    const cv::Point2d c = core::VertexMean(cw.polygon_m);
    cv::Point2d axis = PrincipalAxis(cw.polygon_m);
    if (!site_.lanes.empty()) {
      double best = std::numeric_limits<double>::infinity();
      for (const Lane& lane : site_.lanes) {
        const auto pr = core::ProjectOntoPolyline(lane.centerline_m, c);
        const double d = core::Norm(c - pr.point);
        if (d < best) {
          best = d;
          axis = {-pr.tangent.y, pr.tangent.x};
        }
      }
    } else if (!site_.roads.empty()) {
      double best = std::numeric_limits<double>::infinity();
      for (const Road& road : site_.roads) {
        const double d = core::DistancePointPolygon(c, road.polygon_m);
        if (d < best) {
          best = d;
          const cv::Point2d along = PrincipalAxis(road.polygon_m);
          axis = {-along.y, along.x};
        }
      }
    }
    crosswalk_axis_.push_back(axis);
  }
  predecessors_.assign(site_.lanes.size(), {});
  for (size_t i = 0; i < site_.lanes.size(); ++i) {
    const Lane& lane = site_.lanes[i];
    lane_graph_ = lane_graph_ || !lane.next.empty() || lane.signal_group.has_value();
    for (const std::string& n : lane.next) {
      for (size_t j = 0; j < site_.lanes.size(); ++j) {
        if (site_.lanes[j].id == n) predecessors_[j].push_back(static_cast<int>(i));
      }
    }
  }
}

cv::Matx22d WarningEngine::PositionCov(double sigma_m,
                                       const std::optional<cv::Matx22d>& cov) const {
  const double floor2 = config_.filter.min_sigma_m * config_.filter.min_sigma_m;
  cv::Matx22d r = cov ? *cov : cv::Matx22d(sigma_m * sigma_m, 0, 0, sigma_m * sigma_m);
  r(0, 0) = std::max(r(0, 0), floor2);
  r(1, 1) = std::max(r(1, 1), floor2);
  return r;
}

void WarningEngine::Ingest(const PedestrianObservation& o, int64_t tick_us) {
  ++stats_.observations;
  bool ok = o.t_us <= tick_us && Finite(o.position_m) && std::isfinite(o.sigma_m) &&
            o.sigma_m >= 0 && (!o.covariance_m2 || ValidCov(*o.covariance_m2));
  for (const auto& c : o.p_cross) {
    ok = ok && std::isfinite(c.p) && c.p >= 0 && c.p <= 1 && std::isfinite(c.horizon_s) &&
         c.horizon_s > 0;
  }
  auto it = pedestrians_.find(o.id);
  if (ok && it != pedestrians_.end() && o.t_us < it->second.filter.time_us()) ok = false;
  if (!ok) {
    ++stats_.rejected_observations;
    return;
  }
  const cv::Matx22d R = PositionCov(o.sigma_m, o.covariance_m2);
  if (it == pedestrians_.end()) {
    KinematicFilter f(KinematicFilter::Model::kConstantVelocity,
                      config_.filter.pedestrian_accel_psd, o.t_us, o.position_m, R,
                      config_.filter.pedestrian_init_speed_sigma_mps, 0);
    it = pedestrians_.emplace(o.id, Pedestrian{f, o.t_us, std::nullopt}).first;
  } else {
    it->second.filter.PredictTo(o.t_us);
    it->second.filter.UpdatePosition(o.position_m, R);
  }
  it->second.last_t_us = o.t_us;
  it->second.tentative = o.tentative;
  if (!o.p_cross.empty()) it->second.p_cross = SelectPCross(o.p_cross, config_.p_cross_horizon_s);
}

void WarningEngine::Ingest(const VehicleObservation& o, int64_t tick_us) {
  ++stats_.observations;
  auto positive = [](const std::optional<double>& v, double max) {
    return !v || (std::isfinite(*v) && *v > 0 && *v <= max);
  };
  bool ok =
      o.t_us <= tick_us && Finite(o.position_m) && std::isfinite(o.sigma_m) && o.sigma_m >= 0 &&
      (!o.covariance_m2 || ValidCov(*o.covariance_m2)) && positive(o.length_m, 30) &&
      positive(o.width_m, 10) &&
      (!o.speed_mps || (std::isfinite(*o.speed_mps) && *o.speed_mps >= 0 && *o.speed_mps <= 100)) &&
      (!o.heading_compass_deg || std::isfinite(*o.heading_compass_deg));
  auto it = vehicles_.find(o.id);
  if (ok && it != vehicles_.end() && o.t_us < it->second.filter.time_us()) ok = false;
  if (!ok) {
    ++stats_.rejected_observations;
    return;
  }
  const FilterConfig& fc = config_.filter;
  const cv::Matx22d R = PositionCov(o.sigma_m, o.covariance_m2);
  if (it == vehicles_.end()) {
    KinematicFilter f(KinematicFilter::Model::kConstantAcceleration, fc.vehicle_jerk_psd, o.t_us,
                      o.position_m, R, fc.vehicle_init_speed_sigma_mps,
                      fc.vehicle_init_accel_sigma_mps2);
    Vehicle v{
        f,           o.t_us, config_.vehicle_length_m, config_.vehicle_width_m, -1, std::nullopt,
        std::nullopt};
    it = vehicles_.emplace(o.id, v).first;
  } else {
    it->second.filter.PredictTo(o.t_us);
    it->second.filter.UpdatePosition(o.position_m, R);
  }
  Vehicle& v = it->second;
  v.last_t_us = o.t_us;
  if (o.length_m) v.length_m = *o.length_m;
  if (o.width_m) v.width_m = *o.width_m;
  // The indicator as of the latest observation: unreported now is unknown (a CAM's is held for
  // 1 s by the receiver, v2x/cam_receiver.h), not the last one ever seen.
  v.indicator = o.indicator;
  if (o.speed_mps) {
    // A reported speed: along the reported heading, else along the estimated direction.
    std::optional<cv::Point2d> dir;
    if (o.heading_compass_deg) {
      dir = core::DirectionFromHeadingDeg(*o.heading_compass_deg);
    } else if (v.heading) {
      dir = v.heading;
    }
    if (dir) {
      const cv::Point2d d = *dir, n(-d.y, d.x);
      const double s_along = fc.reported_speed_sigma_mps;
      const double s_across =
          std::max(*o.speed_mps * fc.reported_heading_sigma_deg * kPi / 180, s_along * 0.1);
      // Covariance of speed * direction: speed noise along, heading noise across.
      const cv::Matx22d C =
          s_along * s_along * cv::Matx22d(d.x * d.x, d.x * d.y, d.x * d.y, d.y * d.y) +
          s_across * s_across * cv::Matx22d(n.x * n.x, n.x * n.y, n.x * n.y, n.y * n.y);
      v.filter.UpdateVelocity(*o.speed_mps * d, C);
      if (o.heading_compass_deg) v.heading = d;
    }
  }
}

std::optional<cv::Point2d> WarningEngine::StartDirection(const cv::Point2d& p) const {
  // At a crosswalk: along its axis, into it.
  const int cw = NearestCrosswalk(p);
  if (cw >= 0) {
    const cv::Point2d axis = crosswalk_axis_[cw];
    const cv::Point2d to_centre = core::VertexMean(site_.crosswalks[cw].polygon_m) - p;
    return to_centre.dot(axis) >= 0 ? axis : -axis;
  }
  // Otherwise straight into the road: towards its nearest edge point ...
  int road = -1;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < site_.roads.size(); ++i) {
    const double d = core::DistancePointPolygon(p, site_.roads[i].polygon_m);
    if (d < best) {
      best = d;
      road = static_cast<int>(i);
    }
  }
  if (road >= 0 && best > 0) return Unit(ClosestPointOnPolygon(p, site_.roads[road].polygon_m) - p);
  // ... or, on the road already / without roads, towards the nearest lane's centre-line.
  const Lane* lane = nullptr;
  core::PolylineProjection pr;
  best = std::numeric_limits<double>::infinity();
  for (const Lane& l : site_.lanes) {
    const auto q = core::ProjectOntoPolyline(l.centerline_m, p);
    const double d = core::Norm(p - q.point);
    if (d < best) {
      best = d;
      lane = &l;
      pr = q;
    }
  }
  if (!lane) return std::nullopt;
  const cv::Point2d to_line = pr.point - p;
  if (core::Norm(to_line) > 1e-6) return Unit(to_line);
  return cv::Point2d(-pr.tangent.y, pr.tangent.x);
}

std::optional<cv::Point2d> WarningEngine::ApproachNormal(const cv::Point2d& p) const {
  if (OnRoad(p)) return std::nullopt;
  const core::Polygon2d* nearest = nullptr;
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](const core::Polygon2d& poly) {
    const double d = core::DistancePointPolygon(p, poly);
    if (d < best) {
      best = d;
      nearest = &poly;
    }
  };
  for (const Road& r : site_.roads) consider(r.polygon_m);
  for (const Crosswalk& c : site_.crosswalks) consider(c.polygon_m);
  if (!nearest) return std::nullopt;
  return Unit(ClosestPointOnPolygon(p, *nearest) - p);
}

bool WarningEngine::OnRoad(const cv::Point2d& p) const {
  if (site_.roads.empty() && site_.crosswalks.empty()) return true;
  for (const Road& r : site_.roads) {
    if (core::DistancePointPolygon(p, r.polygon_m) <= config_.pedestrian_radius_m) return true;
  }
  for (const Crosswalk& c : site_.crosswalks) {
    if (core::DistancePointPolygon(p, c.polygon_m) <= config_.pedestrian_radius_m) return true;
  }
  return false;
}

std::string WarningEngine::CrosswalkAt(const cv::Point2d& p) const {
  std::string id;
  double best = std::numeric_limits<double>::infinity();
  for (const Crosswalk& c : site_.crosswalks) {
    const double d = core::DistancePointPolygon(p, c.polygon_m);
    if (d <= config_.crosswalk_near_m && d < best) {
      best = d;
      id = c.id;
    }
  }
  return id;
}

std::vector<WarningEngine::PedestrianPrediction> WarningEngine::PredictPedestrianHypotheses(
    const Pedestrian& ped, int64_t t_us) const {
  const KinematicFilter::Estimate e = ped.filter.EstimateAt(t_us);
  std::vector<PedestrianPrediction> out;
  if (core::Norm(e.velocity_mps) >= config_.standing_speed_mps &&
      SquaredMahalanobis(e.velocity_mps, e.velocity_cov) >= config_.moving_chi2) {
    cv::Point2d v = e.velocity_mps;
    // Off the road, a pedestrian enters it only when its speed towards it is significant;
    // otherwise it keeps to the pavement (walks along the kerb).
    if (const auto n = ApproachNormal(e.position_m)) {
      const double vn = v.dot(*n);
      const double sn = std::sqrt(std::max(0.0, Quadratic(*n, e.velocity_cov)));
      if (vn > 0 && vn < config_.approach_sigmas * sn) v -= vn * *n;
    }
    out.push_back({PedestrianHypothesis::kMoving, PredictPedestrian(e.position_m, v, config_)});
    return out;
  }
  out.push_back(
      {PedestrianHypothesis::kStanding, PredictPedestrian(e.position_m, {0, 0}, config_)});
  // Issue 9, item 2: a standing pedestrian is assumed to start only on the intention model's say;
  // issue 22: at a red pedestrian signal only from p_enter_red, and within walk_start_s of its
  // walk turning green whatever the model says (docs/WARNINGS.md, "Turns and signals").
  bool start = ped.p_cross && *ped.p_cross >= config_.p_enter;
  const int cw = NearestCrosswalk(e.position_m);
  if (cw >= 0) {
    const std::optional<int>& group = site_.crosswalks[cw].signal_group;
    if (const auto state = SignalOf(group)) {
      if (*state != SignalState::kGreen) {
        start = ped.p_cross && *ped.p_cross >= config_.p_enter_red;
      } else {
        const auto since = green_since_us_.find(*group);
        if (since != green_since_us_.end() &&
            t_us - since->second <=
                static_cast<int64_t>(std::llround(config_.walk_start_s * 1e6))) {
          start = true;
        }
      }
    }
  }
  if (start) {
    if (const auto dir = StartDirection(e.position_m)) {
      out.push_back({PedestrianHypothesis::kStarting,
                     PredictPedestrian(e.position_m, config_.start_speed_mps * *dir, config_)});
    }
  }
  return out;
}

void WarningEngine::UpdateSignals(const TickInput& tick) {
  for (const auto& [group, in] : tick.signals) {
    const auto prev = signals_.find(group);
    if (in.state == SignalState::kGreen && prev != signals_.end() &&
        prev->second.state != SignalState::kGreen) {
      green_since_us_[group] = tick.t_us;
    }
    if (in.state != SignalState::kGreen) green_since_us_.erase(group);
    if (in.state == SignalState::kAmber && prev != signals_.end() &&
        prev->second.state != SignalState::kAmber) {
      amber_since_us_[group] = tick.t_us;
    }
    if (in.state != SignalState::kAmber) amber_since_us_.erase(group);
  }
  signals_ = tick.signals;
}

std::optional<SignalState> WarningEngine::SignalOf(const std::optional<int>& group) const {
  if (!group) return std::nullopt;
  const auto it = signals_.find(*group);
  if (it == signals_.end()) return std::nullopt;
  return it->second.state;
}

int WarningEngine::NearestCrosswalk(const cv::Point2d& p) const {
  int cw = -1;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < site_.crosswalks.size(); ++i) {
    const double d = core::DistancePointPolygon(p, site_.crosswalks[i].polygon_m);
    if (d <= config_.crosswalk_near_m && d < best) {
      best = d;
      cw = static_cast<int>(i);
    }
  }
  return cw;
}

std::vector<WarningEngine::VehicleHypothesis> WarningEngine::LaneHypotheses(
    const Vehicle& v, const VehicleMotion& m, const KinematicFilter::Estimate& est) const {
  const EngineConfig& c = config_;
  const std::vector<Lane>& lanes = site_.lanes;
  // At a branch: a vehicle that could still be in a sibling of its lane (another successor of a
  // branching predecessor qualifies too) is predicted from that predecessor, over all of them.
  int base = v.lane;
  std::vector<int> allowed_first;  // the successors of the base the vehicle may be in
  for (int pred : predecessors_[v.lane]) {
    if (lanes[pred].next.size() < 2) continue;
    std::vector<int> qualifying;
    for (const std::string& id : lanes[pred].next) {
      for (size_t j = 0; j < lanes.size(); ++j) {
        if (lanes[j].id != id) continue;
        if (static_cast<int>(j) == v.lane || LaneMatchCost(lanes[j], m.position_m, v.heading, c)) {
          qualifying.push_back(static_cast<int>(j));
        }
      }
    }
    if (qualifying.size() >= 2) {
      base = pred;
      allowed_first = qualifying;
      break;
    }
  }
  const core::PolylineProjection on_base =
      core::ProjectOntoPolyline(lanes[base].centerline_m, m.position_m);
  const double reach = std::max(m.speed_mps, 1.0) * c.horizon_s + 20;
  std::vector<Route> routes = RoutesFrom(lanes, base, on_base.s, reach, c);
  if (!allowed_first.empty()) {
    routes.erase(std::remove_if(routes.begin(), routes.end(),
                                [&](const Route& r) {
                                  return r.lanes.size() < 2 ||
                                         std::find(allowed_first.begin(), allowed_first.end(),
                                                   r.lanes[1]) == allowed_first.end();
                                }),
                 routes.end());
  }
  VehicleEvidence ev;
  ev.indicator = v.indicator;
  ev.lateral_m = core::ProjectOntoPolyline(lanes[v.lane].centerline_m, m.position_m).lateral;
  const double speed = core::Norm(est.velocity_mps);
  if (speed >= 2.0) {
    // Yaw rate of the filtered motion: (v x a) / |v|^2, when its lateral acceleration is
    // significant.
    const cv::Point2d dir = est.velocity_mps * (1 / speed), nrm(-dir.y, dir.x);
    const double a_lat = est.accel_mps2.dot(nrm);
    const double q = nrm.x * nrm.x * est.accel_cov(0, 0) +
                     nrm.x * nrm.y * (est.accel_cov(0, 1) + est.accel_cov(1, 0)) +
                     nrm.y * nrm.y * est.accel_cov(1, 1);
    if (std::abs(a_lat) >= c.accel_sigmas * std::sqrt(std::max(0.0, q))) {
      ev.yaw_rate_dps = a_lat / speed * 180 / kPi;
    }
  }
  const double half_length = v.length_m / 2;
  std::vector<VehicleHypothesis> out;
  double total = 0;
  for (const Route& r : routes) {
    const core::PolylineProjection on_route = core::ProjectOntoPolyline(r.line, m.position_m);
    const double s = on_route.s;
    // The motion along this route's direction here (a turning vehicle at the branch is not
    // slowed by the angle to its matched lane).
    VehicleMotion mr = m;
    mr.heading = on_route.tangent;
    mr.speed_mps = std::max(0.0, est.velocity_mps.dot(mr.heading));
    mr.accel_mps2 = AlongTrackAccel(est, mr.heading, c);
    ev.speed_mps = mr.speed_mps;
    ev.accel_mps2 = mr.accel_mps2;
    VehicleHypothesis h;
    h.speed_mps = mr.speed_mps;
    // The maneuver: the route's turn from the start of the vehicle's own lane (the base's when the
    // route does not take it), so that a vehicle through most of its turn still says "left".
    double from_s = 0;
    for (size_t i = 0; i < r.lanes.size(); ++i) {
      if (r.lanes[i] == v.lane) from_s = r.lane_start_s[i];
    }
    h.maneuver = ManeuverOf(RouteTurnDeg(r, from_s), c);
    h.p = RouteWeight(r, s, h.maneuver, ev, c);
    // The first signal ahead on the route: its stop line (default: the signalled lane's end).
    std::optional<double> stop_s;
    for (size_t i = 0; i < r.lanes.size(); ++i) {
      const Lane& lane = lanes[r.lanes[i]];
      if (!lane.signal_group) continue;
      double stop_front = r.lane_end_s[i];
      if (lane.stop_line_m.size() == 2) {
        const cv::Point2d mid = 0.5 * (lane.stop_line_m[0] + lane.stop_line_m[1]);
        stop_front = r.lane_start_s[i] + core::ProjectOntoPolyline(lane.centerline_m, mid).s;
      }
      const double d = stop_front - (s + half_length);  // front bumper to the stop line
      if (d < -0.5) continue;                           // already across it
      const auto state = SignalOf(lane.signal_group);
      if (state == SignalState::kRed || state == SignalState::kAmber) {
        // ITE kinematics: stopping needs v t_r + v^2 / (2 a) before the line; a vehicle already
        // braking has reacted: it needs v^2 / (2 d) <= a. On amber the reaction runs from the
        // onset (when the engine saw it): after tau seconds only t_r - tau of it is left.
        double t_r = c.signal_reaction_s;
        if (state == SignalState::kAmber) {
          const auto since = amber_since_us_.find(*lane.signal_group);
          if (since != amber_since_us_.end()) {
            t_r = std::clamp(t_r - (last_tick_us_ - since->second) * 1e-6, 0.0, t_r);
          }
        }
        const double vv = mr.speed_mps;
        const bool braking_to_stop =
            mr.accel_mps2 < 0 && vv * vv / (2 * std::max(d, 0.1)) <= c.signal_decel_mps2;
        const bool can_stop = vv < c.min_vehicle_speed_mps || braking_to_stop ||
                              d >= vv * t_r + vv * vv / (2 * c.signal_decel_mps2);
        if (can_stop) {
          stop_s = std::max(s, stop_front - half_length);
        } else if (state == SignalState::kRed) {
          h.runner = true;
        }
        // Amber, and it cannot stop: the dilemma zone's "go" side. ITE's change interval lets
        // such a vehicle clear legally: predicted through, not a red-light runner.
      }
      break;
    }
    h.trajectory = PredictVehicleOnRoute(mr, r, stop_s, c);
    total += h.p;
    out.push_back(std::move(h));
  }
  if (out.empty()) return out;
  for (auto& h : out) h.p = total > 0 ? h.p / total : 1.0 / static_cast<double>(out.size());
  std::stable_sort(
      out.begin(), out.end(),
      [](const VehicleHypothesis& a, const VehicleHypothesis& b) { return a.p > b.p; });
  const double keep = std::min(c.maneuver_p_min, out.front().p);
  out.erase(std::remove_if(out.begin(), out.end(),
                           [&](const VehicleHypothesis& h) { return h.p < keep; }),
            out.end());
  return out;
}

std::vector<WarningEvent> WarningEngine::Process(const TickInput& tick) {
  std::vector<WarningEvent> events;
  if (tick.t_us < last_tick_us_) {
    ++stats_.rejected_ticks;
    return events;
  }
  last_tick_us_ = tick.t_us;
  ++stats_.ticks;
  // update -> prune -> predict -> assess -> decide
  UpdateSignals(tick);
  IngestAll(tick);
  DropLost(tick.t_us, &events);
  const std::map<int64_t, VehiclePrediction> vehicles = PredictVehicles(tick.t_us);
  const std::map<PairKey, Decision> decisions = AssessPairs(tick.t_us, vehicles);
  std::set<PairKey> keys;
  for (const auto& kv : decisions) keys.insert(kv.first);
  for (const auto& kv : pairs_) keys.insert(kv.first);
  for (const PairKey& key : keys) {
    const auto it = decisions.find(key);
    Decide(key, it == decisions.end() ? nullptr : &it->second, tick.t_us, &events);
  }
  std::stable_sort(events.begin(), events.end(), [](const WarningEvent& a, const WarningEvent& b) {
    return a.conflict_id < b.conflict_id;
  });
  return events;
}

void WarningEngine::IngestAll(const TickInput& tick) {
  const int64_t t = tick.t_us;
  // Observations in time order per object (stable: equal times keep their input order).
  std::vector<const PedestrianObservation*> peds;
  for (const auto& o : tick.pedestrians) peds.push_back(&o);
  std::stable_sort(peds.begin(), peds.end(), [](auto* a, auto* b) { return a->t_us < b->t_us; });
  for (const auto* o : peds) Ingest(*o, t);
  std::vector<const VehicleObservation*> vehs;
  for (const auto& o : tick.vehicles) vehs.push_back(&o);
  std::stable_sort(vehs.begin(), vehs.end(), [](auto* a, auto* b) { return a->t_us < b->t_us; });
  for (const auto* o : vehs) Ingest(*o, t);
}

void WarningEngine::DropLost(int64_t t, std::vector<WarningEvent>* events) {
  const EngineConfig& c = config_;
  // Drop objects not seen for lost_after_s; cancel their conflicts.
  const int64_t lost_us = static_cast<int64_t>(std::llround(c.lost_after_s * 1e6));
  for (auto it = pedestrians_.begin(); it != pedestrians_.end();) {
    it = t - it->second.last_t_us > lost_us ? pedestrians_.erase(it) : std::next(it);
  }
  for (auto it = vehicles_.begin(); it != vehicles_.end();) {
    it = t - it->second.last_t_us > lost_us ? vehicles_.erase(it) : std::next(it);
  }
  for (auto it = pairs_.begin(); it != pairs_.end();) {
    const bool ped_lost = !pedestrians_.count(it->first.first);
    const bool veh_lost = !vehicles_.count(it->first.second);
    if (!ped_lost && !veh_lost) {
      ++it;
      continue;
    }
    if (it->second.active) {
      WarningEvent e = it->second.last;
      e.kind = EventKind::kCancel;
      e.t_us = t;
      e.time_to_conflict_s = (e.conflict_t_us - t) * 1e-6;
      e.level = Level::kNone;
      e.reason = ped_lost ? "pedestrian lost" : "vehicle lost";
      events->push_back(e);
      ++stats_.events_cancel;
    }
    it = pairs_.erase(it);
  }
}

std::map<int64_t, WarningEngine::VehiclePrediction> WarningEngine::PredictVehicles(int64_t t) {
  const EngineConfig& c = config_;
  std::map<int64_t, VehiclePrediction> vpred;
  for (auto& [id, v] : vehicles_) {
    VehiclePrediction vp;
    vp.est = v.filter.EstimateAt(t);
    vp.length_m = v.length_m;
    vp.width_m = v.width_m;
    const double speed = core::Norm(vp.est.velocity_mps);
    const bool ready = vp.est.VelocitySigma() <= c.filter.vehicle_ready_sigma_mps;
    if (ready && speed >= c.min_vehicle_speed_mps) v.heading = vp.est.velocity_mps * (1 / speed);
    v.lane = MatchLane(site_.lanes, vp.est.position_m, v.heading, c, v.lane);
    VehicleMotion m;
    m.position_m = vp.est.position_m;
    if (v.lane >= 0) {
      m.lane = &site_.lanes[v.lane];
      m.heading = core::ProjectOntoPolyline(m.lane->centerline_m, m.position_m).tangent;
    } else if (v.heading) {
      m.heading = *v.heading;
    }
    m.speed_mps = std::max(0.0, vp.est.velocity_mps.dot(m.heading));
    m.accel_mps2 = AlongTrackAccel(vp.est, m.heading, c);
    vp.speed_mps = m.speed_mps;
    vp.moving = ready && (v.lane >= 0 || v.heading) && m.speed_mps >= c.min_vehicle_speed_mps;
    if (vp.moving && lane_graph_ && v.lane >= 0) vp.hypotheses = LaneHypotheses(v, m, vp.est);
    if (vp.moving && vp.hypotheses.empty()) {
      VehicleHypothesis h;
      h.speed_mps = m.speed_mps;
      h.trajectory = PredictVehicle(m, c);
      if (m.lane && m.lane->centerline_m.size() >= 2) {
        // The lane's own turn, start to end (a lane without successors).
        const auto& cl = m.lane->centerline_m;
        const cv::Point2d t0 = Unit(cl[1] - cl[0]);
        const cv::Point2d t1 = Unit(cl.back() - cl[cl.size() - 2]);
        h.maneuver = ManeuverOf(std::atan2(core::Cross(t0, t1), t0.dot(t1)) * 180 / kPi, c);
      }
      vp.hypotheses.push_back(std::move(h));
    }
    vpred.emplace(id, std::move(vp));
  }

  return vpred;
}

// The most severe pedestrian hypothesis decides each pair.
std::map<WarningEngine::PairKey, WarningEngine::Decision> WarningEngine::AssessPairs(
    int64_t t, const std::map<int64_t, VehiclePrediction>& vpred) {
  const EngineConfig& c = config_;
  std::map<PairKey, Decision> decisions;
  for (const auto& [pid, ped] : pedestrians_) {
    const KinematicFilter::Estimate pe = ped.filter.EstimateAt(t);
    if (pe.VelocitySigma() > c.filter.pedestrian_ready_sigma_mps) continue;
    const auto hyps = PredictPedestrianHypotheses(ped, t);
    for (const auto& [vid, vp] : vpred) {
      if (!vp.moving) continue;
      Decision best;
      bool have = false;
      for (const auto& vh : vp.hypotheses) {
        for (const auto& h : hyps) {
          PairAssessment a = AssessPair(h.trajectory, vh.trajectory, vp.length_m, vp.width_m, c);
          ++stats_.pairs_assessed;
          if (c.pedestrian_on_road && a.has_candidate && !OnRoad(a.conflict_point_m)) {
            a.conflict = a.hold = false;
          }
          auto rank = [](const PairAssessment& x) {
            return std::make_tuple(x.conflict, x.hold, x.has_candidate, -x.conflict_time_s);
          };
          if (!have || rank(a) > rank(best.a)) {
            best.a = a;
            best.hypothesis = h.hypothesis;
            best.maneuver = vh.maneuver;
            best.maneuver_p = vh.p;
            best.runner = vh.runner;
            best.speed_mps = vh.speed_mps;
            have = true;
          }
        }
      }
      if (best.runner && best.a.has_candidate) {
        // Pedestrians crossing on their green (walk) at the conflict point.
        const int cw = NearestCrosswalk(best.a.conflict_point_m);
        best.runner_on_green =
            cw >= 0 && SignalOf(site_.crosswalks[cw].signal_group) == SignalState::kGreen;
      }
      best.ped = pe;
      best.veh = vp.est;
      best.p_cross = ped.p_cross;
      best.tentative = ped.tentative;
      decisions.emplace(std::make_pair(pid, vid), best);
    }
  }

  return decisions;
}

// The per-pair state machine: onset -> issued (levels with hysteresis, re-issue) -> cancel.
void WarningEngine::Decide(const PairKey& key, const Decision* d, int64_t t,
                           std::vector<WarningEvent>* events) {
  const EngineConfig& c = config_;
  const int64_t period_us = static_cast<int64_t>(std::llround(1e6 / c.reissue_hz));
  const int64_t clear_us = static_cast<int64_t>(std::llround(c.clear_hold_s * 1e6));
  const int64_t lower_us = static_cast<int64_t>(std::llround(c.level_down_hold_s * 1e6));
  const bool conflict = d && d->a.conflict;
  const bool holding = d && d->a.hold && d->a.has_candidate;
  Level raw =
      d && d->a.has_candidate ? LevelFor(d->a.conflict_time_s, d->speed_mps, c) : Level::kNone;
  // A red-light runner's conflict with pedestrians on their green is warned at once.
  const bool at_once = conflict && d->runner_on_green;
  if (at_once) raw = std::max(raw, Level::kWarning);
  // An unconfirmed pedestrian track is never imminent on its own (docs/WARNINGS.md, "Tentative
  // pedestrians"); the level escalates at once when the track is confirmed.
  if (d && d->tentative) raw = std::min(raw, Level::kWarning);
  auto st_it = pairs_.find(key);
  if (st_it == pairs_.end()) {
    if (!(conflict && raw >= Level::kAdvisory)) return;
    st_it = pairs_.emplace(key, PairState{}).first;
  }
  PairState& st = st_it->second;

  auto fill = [&](EventKind kind) {
    WarningEvent e = st.last;
    e.kind = kind;
    e.conflict_id = st.id;
    e.t_us = t;
    e.pedestrian_id = key.first;
    e.vehicle_id = key.second;
    if (d) {
      e.pedestrian_position_m = d->ped.position_m;
      e.pedestrian_velocity_mps = d->ped.velocity_mps;
      e.vehicle_position_m = d->veh.position_m;
      e.vehicle_velocity_mps = d->veh.velocity_mps;
      e.vehicle_speed_mps = d->speed_mps;
      const auto v = vehicles_.find(key.second);
      e.lane_id = v != vehicles_.end() && v->second.lane >= 0 ? site_.lanes[v->second.lane].id : "";
      e.p_cross = d->p_cross;
      e.hypothesis = d->hypothesis;
      if (d->a.has_candidate) {  // while a conflict only holds, the hypothesis that raised it
        e.maneuver = d->maneuver;
        e.maneuver_p = d->maneuver_p;
        // Once a conflict's vehicle was a red-light runner it stays one for that conflict: past
        // its stop line the route has no signal ahead, which must not read as "not a runner".
        e.red_light_runner = d->runner || (st.active && st.last.red_light_runner);
      }
      e.tentative = d->tentative;
      e.min_distance_m = d->a.min_distance_m;
      e.pet_s = d->a.pet_s;
      if (d->a.has_candidate) {
        e.conflict_t_us = t + static_cast<int64_t>(std::llround(d->a.conflict_time_s * 1e6));
        e.conflict_point_m = d->a.conflict_point_m;
        e.crosswalk_id = CrosswalkAt(d->a.conflict_point_m);
      }
    }
    e.time_to_conflict_s = (e.conflict_t_us - t) * 1e-6;
    e.level = kind == EventKind::kCancel ? Level::kNone : st.level;
    e.reason = kind == EventKind::kCancel ? "cleared" : "";
    if (kind != EventKind::kCancel) st.last = e;
    events->push_back(e);
  };

  if (!st.active) {
    st.onset = conflict && raw >= Level::kAdvisory ? st.onset + 1 : 0;
    if (st.onset == 0) {
      pairs_.erase(st_it);
      return;
    }
    if (st.onset >= (at_once ? 1 : c.onset_ticks)) {
      st.active = true;
      st.id = next_conflict_id_++;
      st.level = raw;
      st.next_issue_us = t + period_us;
      st.clear_since_us = st.lower_since_us = -1;
      fill(EventKind::kNew);
      ++stats_.events_new;
    }
    return;
  }

  if (holding) {
    st.clear_since_us = -1;
  } else if (st.clear_since_us < 0) {
    st.clear_since_us = t;
  }
  if (st.clear_since_us >= 0 && t - st.clear_since_us >= clear_us) {
    fill(EventKind::kCancel);
    ++stats_.events_cancel;
    pairs_.erase(st_it);
    return;
  }
  Level level = st.level;
  if (conflict && raw > st.level) {
    level = raw;  // escalation is never delayed
    st.lower_since_us = -1;
  } else if (holding && std::max(raw, Level::kAdvisory) < st.level) {
    // Lower only when the time is past the current level's threshold by the margin, for
    // level_down_hold_s.
    const Level sticky = LevelFor(d->a.conflict_time_s - c.level_down_margin_s, d->speed_mps, c);
    if (sticky >= st.level) {
      st.lower_since_us = -1;
    } else {
      if (st.lower_since_us < 0) st.lower_since_us = t;
      if (t - st.lower_since_us >= lower_us) {
        level = std::max(raw, Level::kAdvisory);
        st.lower_since_us = -1;
      }
    }
  } else {
    st.lower_since_us = -1;
  }
  const bool changed = level != st.level;
  st.level = level;
  if (changed || t + kScheduleSlackUs >= st.next_issue_us) {
    fill(EventKind::kUpdate);
    ++stats_.events_update;
    st.next_issue_us = changed ? t + period_us : st.next_issue_us + period_us;
    if (st.next_issue_us <= t + kScheduleSlackUs) st.next_issue_us = t + period_us;
  }
}

std::vector<WarningEvent> WarningEngine::ActiveConflicts() const {
  std::vector<WarningEvent> out;
  for (const auto& kv : pairs_) {
    if (kv.second.active) out.push_back(kv.second.last);
  }
  std::sort(out.begin(), out.end(), [](const WarningEvent& a, const WarningEvent& b) {
    return a.conflict_id < b.conflict_id;
  });
  return out;
}

}  // namespace p2cws::warn
