#include "features/metric_features.h"

#include <cmath>
#include <limits>
#include <map>

#include "core/geometry2d.h"
#include "orientation/orientation.h"

namespace p2cws::features {

namespace {
std::optional<double> Cos(const cv::Point2d& a, const cv::Point2d& b) {
  const double na = core::Norm(a), nb = core::Norm(b);
  if (na == 0 || nb == 0) return std::nullopt;
  return a.dot(b) / (na * nb);
}
cv::Point2d Centre(const core::BoxTlwhPx& b) { return {b.CenterX(), b.CenterY()}; }
}  // namespace

cv::Point2d FootPointPx(const core::BoxTlwhPx& box) { return {box.CenterX(), box.Bottom()}; }

int ToeLocation(const site::Site& site, const std::vector<cv::Point2d>& points_px) {
  std::map<int, int> votes;
  for (const auto& p : points_px) {
    const int u = static_cast<int>(std::floor(p.x)), v = static_cast<int>(std::floor(p.y));
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        if (du == 0 && dv == 0) continue;  // the 8 neighbours, not the toe pixel itself
        const int label = site.SemanticAt(u + du, v + dv);
        if (label >= 0) ++votes[label];
      }
  }
  int best = -1, best_n = 0;
  for (const auto& [label, n] : votes)
    if (n > best_n) {
      best = label;
      best_n = n;
    }
  return best;
}

MetricExtractor::MetricExtractor(const site::Site& site, MetricConfig config)
    : site_(site), config_(config) {}

void MetricExtractor::Forget(int track_id) {
  peds_.erase(track_id);
  vehicles_.erase(track_id);
}

cv::Point2d MetricExtractor::MotionPosition(const core::BoxTlwhPx& box) const {
  return site_.ground ? site_.ground->ToM(FootPointPx(box)) : Centre(box);
}

void MetricExtractor::Push(History* h, const Sample& s) const {
  if (!h->samples.empty() && s.t_us <= h->samples.back().t_us) h->samples.clear();  // time reset
  h->samples.push_back(s);
  const int64_t keep_us = static_cast<int64_t>(config_.history_s * 1e6);
  while (h->samples.size() > 2 && s.t_us - h->samples.front().t_us > keep_us)
    h->samples.pop_front();
}

bool MetricExtractor::Velocity(const History& h, cv::Point2d* v) const {
  if (h.samples.size() < 2) return false;
  const Sample& now = h.samples.back();
  const int64_t min_dt = static_cast<int64_t>(config_.min_speed_dt_s * 1e6);
  // The newest sample at least min_dt before now (eq. 7: dt >= 0.5 s).
  for (auto it = h.samples.rbegin() + 1; it != h.samples.rend(); ++it) {
    const int64_t dt = now.t_us - it->t_us;
    if (dt >= min_dt) {
      *v = (now.pos - it->pos) * (1e6 / static_cast<double>(dt));
      return true;
    }
  }
  return false;
}

MetricExtractor::Moving MetricExtractor::UpdateMotion(std::unordered_map<int, History>* tracks,
                                                      int id, const core::BoxTlwhPx& box,
                                                      int64_t t_us) {
  Moving m;
  History& h = (*tracks)[id];
  m.pos = MotionPosition(box);
  Push(&h, {t_us, m.pos, static_cast<double>(box.h)});
  m.has_vel = Velocity(h, &m.vel);
  if (m.has_vel && site_.HasGround()) {
    // Image velocity of the box centre over the same samples, from the homography inverse.
    const cv::Point2d a = site_.ground->ToPx(m.pos - m.vel * 0.1), b = site_.ground->ToPx(m.pos);
    m.vel_px = (b - a) * 10.0;
  } else if (m.has_vel) {
    m.vel_px = m.vel;
  }
  return m;
}

cv::Point2d MetricExtractor::ImageDirToFrame(const cv::Point2d& at_px,
                                             const cv::Point2d& dir_px) const {
  if (!site_.HasGround()) return dir_px;
  const double n = core::Norm(dir_px);
  if (n == 0) return cv::Point2d(0, 0);
  return site_.ground->ToM(at_px + dir_px * (20.0 / n)) - site_.ground->ToM(at_px);
}

int MetricExtractor::GroupSize(const MetricFrame& f, const std::vector<Moving>& ped,
                               size_t i) const {
  const bool ground = site_.HasGround();
  const double H_ped = site_.heights.person_m;
  const MetricPedestrian& p = f.pedestrians[i];
  const double h = p.box.h;
  int group = 0;
  for (size_t j = 0; j < ped.size(); ++j) {
    if (j == i) continue;
    const double d =
        ground ? core::Norm(ped[i].pos - ped[j].pos)
               : KnowledgeBaseDistanceM(Centre(p.box), h, H_ped, Centre(f.pedestrians[j].box),
                                        f.pedestrians[j].box.h, H_ped);
    if (d < 0.5 * site_.norm.group_diameter_m) ++group;
  }
  return group;
}

std::optional<cv::Point2d> MetricExtractor::BodyDirection(const MetricPedestrian& p,
                                                          const cv::Point2d& foot,
                                                          const Moving& m) const {
  std::optional<cv::Point2d> body;
  if (p.pose) {
    if (auto line = orientation::BodyOrientation(*p.pose)) {
      // World x to the image right, z away from the camera: away is up in the image.
      const cv::Point2d img(line->direction_world.x, -line->direction_world.z);
      if (core::Norm(img) > 1e-6) body = ImageDirToFrame(foot, img);
    }
  }
  if (!body && m.has_vel && core::Norm(m.vel) > 0) body = m.vel;
  return body;
}

void MetricExtractor::ClosestApproachingVehicle(const MetricFrame& f,
                                                const std::vector<Moving>& veh,
                                                const MetricPedestrian& p, const Moving& me,
                                                const std::optional<cv::Point2d>& body,
                                                MetricResult* r) const {
  const bool ground = site_.HasGround();
  const double H_ped = site_.heights.person_m;
  const cv::Point2d foot = FootPointPx(p.box);
  const double h = p.box.h;
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < veh.size(); ++k) {
    const MetricVehicle& v = f.vehicles[k];
    if (!veh[k].has_vel) continue;
    const double H_v = site_.heights.For(v.cls);
    const double v_speed = core::Norm(veh[k].vel) * (ground ? 1.0 : H_v / v.box.h);
    if (v_speed < config_.min_vehicle_speed_mps) continue;
    // Approaching: the distance decreases, d/dt |p - q| < 0.
    const cv::Point2d rel = me.pos - veh[k].pos;
    const cv::Point2d vrel = (me.has_vel ? me.vel : cv::Point2d(0, 0)) - veh[k].vel;
    if (rel.dot(vrel) >= 0) continue;
    // Front-middle: the end of the bottom edge in the direction of horizontal image motion,
    // the bottom centre when the vehicle moves mostly along the image's vertical.
    cv::Point2d front(v.box.CenterX(), v.box.Bottom());
    if (std::abs(veh[k].vel_px.x) >= std::abs(veh[k].vel_px.y))
      front.x += (veh[k].vel_px.x >= 0 ? 0.5 : -0.5) * v.box.w;
    const double d = ground ? core::Norm(*r->ground_m - site_.ground->ToM(front))
                            : KnowledgeBaseDistanceM(foot, h, H_ped, front, v.box.h, H_v);
    if (d < best) {
      best = d;
      r->vehicle_id = v.track_id;
      r->m.vehicle_distance_m = static_cast<float>(d);
      r->m.vehicle_speed_mps = static_cast<float>(v_speed);
      r->m.v2p_cos.reset();
      if (body) {
        if (auto c = Cos(*body, veh[k].vel)) r->m.v2p_cos = static_cast<float>(*c);
      }
    }
  }
}

void MetricExtractor::NearestCrosswalk(const MetricPedestrian& p,
                                       const std::optional<cv::Point2d>& body,
                                       MetricResult* r) const {
  const bool ground = site_.HasGround();
  const double H_ped = site_.heights.person_m;
  const cv::Point2d foot = FootPointPx(p.box);
  const double h = p.box.h;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& cw : site_.crosswalks)
    for (const auto& e : cw.entrances) {
      const cv::Point2d mid = e.MidpointPx();
      const double d = ground ? core::Norm(*r->ground_m - site_.ground->ToM(mid))
                              : H_ped / h * core::Norm(foot - mid);
      if (d < best) {
        best = d;
        r->m.crosswalk_distance_m = static_cast<float>(d);
        r->m.crosswalk_cos.reset();
        const cv::Point2d line =
            ground ? site_.ground->ToM(e.p1_px) - site_.ground->ToM(e.p2_px) : e.p1_px - e.p2_px;
        if (body) {
          if (auto c = Cos(*body, line)) r->m.crosswalk_cos = static_cast<float>(*c);
        }
      }
    }
}

void MetricExtractor::Location(const MetricPedestrian& p, MetricResult* r) const {
  if (p.pose) {
    const auto& lt = p.pose->image[core::kLeftFootIndex];
    const auto& rt = p.pose->image[core::kRightFootIndex];
    r->m.location_class = ToeLocation(site_, {{lt.u_px, lt.v_px}, {rt.u_px, rt.v_px}});
  } else {
    r->m.location_class =
        ToeLocation(site_, {{p.box.x, p.box.Bottom()}, {p.box.Right(), p.box.Bottom()}});
  }
  r->in_road = site_.InRoadPx(FootPointPx(p.box));
  r->m.crossing = r->in_road ? 1 : 0;
}

void MetricExtractor::PedestrianFeatures(const MetricFrame& f, const std::vector<Moving>& veh,
                                         const std::vector<Moving>& ped, size_t i,
                                         MetricResult* r) const {
  const MetricPedestrian& p = f.pedestrians[i];
  const bool ground = site_.HasGround();
  r->m.frame = f.frame;
  const cv::Point2d foot = FootPointPx(p.box);
  const double h = p.box.h;
  if (ground) r->ground_m = site_.ground->ToM(foot);
  // Speed, eq. (7).
  if (ped[i].has_vel) {
    r->velocity = ped[i].vel;
    r->m.speed_mps =
        static_cast<float>(core::Norm(ped[i].vel) * (ground ? 1.0 : site_.heights.person_m / h));
  }
  // Group: other pedestrians within the circle of group_diameter_m.
  r->m.group_size = GroupSize(f, ped, i);
  const std::optional<cv::Point2d> body = BodyDirection(p, foot, ped[i]);
  // Closest approaching vehicle (Sec. V-B, eq. 8), to its front-middle point.
  ClosestApproachingVehicle(f, veh, p, ped[i], body, r);
  // Nearest crosswalk entrance midpoint.
  NearestCrosswalk(p, body, r);
  // Location semantics under the toes (box bottom corners without a pose).
  Location(p, r);
}

void MetricExtractor::Process(const MetricFrame& f, std::vector<MetricResult>* out) {
  const size_t np = f.pedestrians.size(), nv = f.vehicles.size();
  out->assign(np, MetricResult{});
  std::vector<Moving> veh(nv), ped(np);
  for (size_t k = 0; k < nv; ++k)
    veh[k] = UpdateMotion(&vehicles_, f.vehicles[k].track_id, f.vehicles[k].box, f.t_us);
  for (size_t i = 0; i < np; ++i)
    ped[i] = UpdateMotion(&peds_, f.pedestrians[i].track_id, f.pedestrians[i].box, f.t_us);
  for (size_t i = 0; i < np; ++i) PedestrianFeatures(f, veh, ped, i, &(*out)[i]);
}

}  // namespace p2cws::features
