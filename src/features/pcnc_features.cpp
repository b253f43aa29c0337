#include "features/pcnc_features.h"

#include <cmath>
#include <limits>
#include <map>

#include "core/geometry2d.h"

namespace p2cws::features {

cv::Point2d PcncCentre(const core::BoxTlwhPx& b) {
  return {static_cast<double>(b.x) + static_cast<double>(b.w) / 2,
          static_cast<double>(b.y) + static_cast<double>(b.h) / 2};
}

PcncMotion PcncMotionStep(const PcncMotionState& prev, const cv::Point2d& c, double h,
                          int64_t frame, double fps, double mean_height_m, double norm) {
  PcncMotion m;
  if (!prev.valid || frame <= prev.frame) return m;  // first row: d = 0, speed = 0
  m.d = c - prev.c;
  // Reference: |d| * fps * H / (mean of the two heights) / frame gap / N.
  m.speed = core::Norm(m.d) * 2.0 * fps * mean_height_m /
            ((h + prev.h) * static_cast<double>(frame - prev.frame) * norm);
  return m;
}

double PcncOneMinusCos(const cv::Point2d& a, const cv::Point2d& b) {
  const double na = core::Norm(a), nb = core::Norm(b);
  if (na == 0 || nb == 0) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - a.dot(b) / (na * nb);
}

int PcncLocation(const site::Site& site, const std::vector<cv::Point2d>& points_px) {
  std::map<int, int> votes;  // ordered: ties resolve to the smallest class index
  for (const auto& p : points_px) {
    // Pixel indices as the reference's int() of the projected coordinates.
    const int u = static_cast<int>(std::floor(p.x)), v = static_cast<int>(std::floor(p.y));
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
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

PcncExtractor::PcncExtractor(const site::Site& site) : site_(site) {}

void PcncExtractor::Forget(int track_id) {
  peds_.erase(track_id);
  vehicles_.erase(track_id);
}

void PcncExtractor::Process(const PcncFrame& f, std::vector<PcncScalars>* out) {
  const double h_ped = site_.heights.person_m, n_ped = site_.norm.ped_speed_mps;
  // Reference: one vehicle height (a car's) for every vehicle class.
  const double h_veh = site_.heights.car_m, n_veh = site_.norm.vehicle_speed_mps;
  const size_t np = f.pedestrians.size(), nv = f.vehicles.size();
  out->assign(np, PcncScalars{});
  // Motion of every track present in this frame, against its previous row.
  ped_motion_.resize(np);
  veh_motion_.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    const auto& v = f.vehicles[i];
    const cv::Point2d c = PcncCentre(v.box);
    PcncMotionState& st = vehicles_[v.track_id];
    veh_motion_[i] = PcncMotionStep(st, c, v.box.h, f.frame, f.fps, h_veh, n_veh);
    st = {true, c, static_cast<double>(v.box.h), f.frame};
  }
  for (size_t i = 0; i < np; ++i) {
    const auto& p = f.pedestrians[i];
    const cv::Point2d c = PcncCentre(p.box);
    PcncMotionState& st = peds_[p.track_id];
    ped_motion_[i] = PcncMotionStep(st, c, p.box.h, f.frame, f.fps, h_ped, n_ped);
    st = {true, c, static_cast<double>(p.box.h), f.frame};
  }
  for (size_t i = 0; i < np; ++i) {
    const auto& p = f.pedestrians[i];
    PcncScalars& s = (*out)[i];
    const cv::Point2d c = PcncCentre(p.box);
    const double h = p.box.h;
    const cv::Point2d d_ped = ped_motion_[i].d;
    s.motion_px = d_ped;
    s.p_speed = ped_motion_[i].speed;
    // Group: the reference compares |c_i - c_j| * H / h_i with the group "diameter" (5) as a
    // radius.
    int group = 0;
    for (size_t j = 0; j < np; ++j) {
      if (j == i) continue;
      if (core::Norm(c - PcncCentre(f.pedestrians[j].box)) * h_ped / h <
          site_.norm.group_diameter_m)
        ++group;
    }
    s.n_group = group;
    // Nearest vehicle by pixel distance, whether approaching or not.
    double best = std::numeric_limits<double>::infinity();
    size_t best_v = nv;
    for (size_t k = 0; k < nv; ++k) {
      const double d = core::Norm(c - PcncCentre(f.vehicles[k].box));
      if (d < best) {
        best = d;
        best_v = k;
      }
    }
    if (best_v < nv) {
      s.vehicle_id = f.vehicles[best_v].track_id;
      // The vehicle's height constant over the pedestrian's pixel height.
      s.v_dist = std::exp(-best * h_veh / (site_.norm.vehicle_dist_m * h));
      s.v_angle = PcncOneMinusCos(d_ped, veh_motion_[best_v].d);
      const double vs = veh_motion_[best_v].speed;
      s.v_speed = vs >= 0.05 ? vs : 0.0;
    }
    // Crosswalk entrance by distance to p1 + p2 (the reference's sum for the midpoint).
    best = std::numeric_limits<double>::infinity();
    const site::Entrance* entrance = nullptr;
    for (const auto& cw : site_.crosswalks)
      for (const auto& e : cw.entrances) {
        const double d = core::Norm(c - (e.p1_px + e.p2_px));
        if (d < best) {
          best = d;
          entrance = &e;
        }
      }
    if (entrance) {
      s.e_dist = std::exp(-best * h_ped / (site_.norm.crosswalk_dist_m * h));
      s.e_angle = PcncOneMinusCos(d_ped, entrance->p1_px - entrance->p2_px);
    }
    // Location under the heels (box bottom corners without a pose).
    if (p.heels_px.empty()) {
      s.e_loc = PcncLocation(site_, {{p.box.x, p.box.Bottom()}, {p.box.Right(), p.box.Bottom()}});
    } else {
      s.e_loc = PcncLocation(site_, p.heels_px);
    }
  }
}

void StorePcncScalars(const PcncScalars& s, features::FeatureValues* v) {
  (*v)[features::kFeatNGroup] = s.n_group;
  (*v)[features::kFeatPSpeed] = s.p_speed;
  (*v)[features::kFeatVDist] = s.v_dist;
  (*v)[features::kFeatVAngle] = s.v_angle;
  (*v)[features::kFeatVSpeed] = s.v_speed;
  (*v)[features::kFeatEDist] = s.e_dist;
  (*v)[features::kFeatEAngle] = s.e_angle;
  (*v)[features::kFeatELoc] = s.e_loc;
}

}  // namespace p2cws::features
