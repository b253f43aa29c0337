#include "analytics/conflict_recorder.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace p2cws::analytics {
namespace {

constexpr double kRadToDeg = 57.295779513082320876;

int64_t FloorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

const core::GroundVehicle* FindVehicle(const core::FrameResult& r, int64_t id) {
  for (const auto& v : r.vehicles) {
    if (v.id == id) return &v;
  }
  return nullptr;
}
const core::Track* FindTrack(const core::FrameResult& r, int64_t id) {
  for (const auto& t : r.tracks) {
    if (t.id == id) return &t;
  }
  return nullptr;
}
const core::PedestrianResult* FindPedestrian(const core::FrameResult& r, int64_t id) {
  for (const auto& p : r.pedestrians) {
    if (p.track_id == id) return &p;
  }
  return nullptr;
}
bool IsVehicleClass(core::ObjectClass c) {
  return c == core::ObjectClass::kCar || c == core::ObjectClass::kBus ||
         c == core::ObjectClass::kTruck;
}

}  // namespace

ConflictRecorder::ConflictRecorder(RecorderConfig config) : config_(std::move(config)) {}

std::optional<double> ConflictRecorder::Finite(double v) {
  if (std::isfinite(v)) return v;
  ++stats_.non_finite_values;
  return std::nullopt;
}

void ConflictRecorder::Add(const core::FrameResult& r, RecorderOutput* out) {
  const int64_t unix_ms = FloorDiv(r.unix_us, 1000);
  for (const auto& e : r.warnings) {
    OnEvent(e, FloorDiv(r.unix_us + (e.t_us - r.t_us), 1000), r, out);
  }
  Sample(r, unix_ms);
  Count(r, unix_ms, out);
}

void ConflictRecorder::OnEvent(const core::WarningEvent& e, int64_t unix_ms,
                               const core::FrameResult& r, RecorderOutput* out) {
  auto it = open_.find(e.conflict_id);
  if (e.kind == core::EventKind::kCancel) {
    if (it != open_.end()) {
      Finalise(it->second, unix_ms, out);
      open_.erase(it);
    }
    return;
  }
  if (it == open_.end()) {
    if (open_.size() >= config_.max_open_conflicts) {
      ++stats_.conflicts_not_recorded;
      return;
    }
    it = open_.emplace(e.conflict_id, Open{}).first;
    ++stats_.conflicts_started;
    ConflictRecord& c = it->second.c.record;
    c.rsu_id = config_.rsu_id;
    c.camera = config_.camera;
    c.conflict_id = e.conflict_id;
    c.pedestrian_id = e.pedestrian_id;
    c.vehicle_id = e.vehicle_id;
    c.start_unix_ms = unix_ms;
    c.max_level = e.level;
    const core::GroundVehicle* v = FindVehicle(r, e.vehicle_id);
    int64_t track_id = e.vehicle_id;
    if (v != nullptr && v->from_obu) {
      track_id = v->fused_track_id;
      c.vehicle_source = v->label.rfind("its-", 0) == 0 ? "cam"
                         : v->fused_track_id >= 0       ? "fused"
                                                        : "obu";
    }
    const core::Track* t = track_id >= 0 ? FindTrack(r, track_id) : nullptr;
    if (t != nullptr && t->cls != core::ObjectClass::kPerson) {
      c.vehicle_class = core::ObjectClassName(t->cls);
    }
  }
  Open& o = it->second;
  ConflictRecord& c = o.c.record;
  c.max_level = std::max(c.max_level, e.level);
  auto keep_min = [](std::optional<double>* acc, std::optional<double> v) {
    if (v && (!*acc || *v < **acc)) *acc = v;
  };
  // A negative time to conflict is a conflict time already passed (an event after the decision
  // lost its candidate keeps the last one): not a TTC.
  if (const auto ttc = Finite(e.time_to_conflict_s); ttc && *ttc >= 0) keep_min(&c.min_ttc_s, ttc);
  keep_min(&c.min_distance_m, Finite(e.min_distance_m));
  if (e.pet_s) keep_min(&o.predicted_pet_s, Finite(*e.pet_s));
  if (e.p_cross) {
    const auto p = Finite(*e.p_cross);
    if (p && (!c.p_cross_max || *p > *c.p_cross_max)) c.p_cross_max = p;
  }
  if (core::HasLaneManeuver(e) && (!o.maneuver || e.level > o.maneuver_level)) {
    o.maneuver = e.maneuver;
    o.maneuver_level = e.level;
  }
  const bool first_warning = !o.warned && e.level >= core::Level::kWarning;
  if (first_warning || !c.point_x_m) {
    c.vehicle_speed_mps = Finite(e.vehicle_speed_mps);
    c.pedestrian_speed_mps =
        Finite(core::Hypot(e.pedestrian_velocity_mps.x, e.pedestrian_velocity_mps.y));
    c.point_x_m = Finite(e.conflict_point_m.x);
    c.point_y_m = Finite(e.conflict_point_m.y);
    if (!c.point_x_m || !c.point_y_m) c.point_x_m = c.point_y_m = std::nullopt;
    c.crosswalk_id = e.crosswalk_id.empty() ? std::nullopt : std::optional(e.crosswalk_id);
    c.lane_id = e.lane_id.empty() ? std::nullopt : std::optional(e.lane_id);
    o.warned = o.warned || first_warning;
  }
}

void ConflictRecorder::Sample(const core::FrameResult& r, int64_t unix_ms) {
  for (const auto& a : r.active_warnings) {
    auto it = open_.find(a.conflict_id);
    if (it == open_.end()) continue;
    Open& o = it->second;
    if (o.last_sample_ms >= 0 && unix_ms - o.last_sample_ms < config_.sample_period_ms) continue;
    if (o.c.samples.size() >= config_.max_samples) {
      ++stats_.samples_dropped;
      continue;
    }
    o.last_sample_ms = unix_ms;
    ConflictSample s;
    s.t_unix_ms = unix_ms;
    s.level = a.level;
    s.ttc_s = Finite(a.time_to_conflict_s);
    s.min_distance_m = Finite(a.min_distance_m);
    // Positions: this frame's observations where there are (the engine's event may be a
    // re-issue period old), else the event's filtered ones.
    cv::Point2d ped = a.pedestrian_position_m, veh = a.vehicle_position_m;
    const cv::Point2d ped_v = a.pedestrian_velocity_mps;  // the engine's filtered estimate
    if (const auto* p = FindPedestrian(r, a.pedestrian_id); p != nullptr && p->ground_m) {
      ped = *p->ground_m;
    }
    if (const auto* v = FindVehicle(r, a.vehicle_id); v != nullptr) veh = v->position_m;
    s.pedestrian_x_m = Finite(ped.x);
    s.pedestrian_y_m = Finite(ped.y);
    s.vehicle_x_m = Finite(veh.x);
    s.vehicle_y_m = Finite(veh.y);
    s.vehicle_speed_mps = Finite(a.vehicle_speed_mps);
    s.pedestrian_speed_mps = Finite(core::Hypot(ped_v.x, ped_v.y));
    if (a.p_cross) s.p_cross = Finite(*a.p_cross);
    if (std::isfinite(a.vehicle_velocity_mps.x) && std::isfinite(a.vehicle_velocity_mps.y)) {
      s.vehicle_vx_mps = a.vehicle_velocity_mps.x;
      s.vehicle_vy_mps = a.vehicle_velocity_mps.y;
    }
    o.c.samples.push_back(s);
    ++stats_.samples;
  }
}

void ConflictRecorder::Finalise(Open& o, int64_t end_unix_ms, RecorderOutput* out) {
  ConflictRecord& c = o.c.record;
  c.end_unix_ms = std::max(end_unix_ms, c.start_unix_ms);
  const auto& samples = o.c.samples;

  // Manoeuvre: the engine's lane hypothesis when its events had one, else the direction of
  // travel at the first and the last sample while moving.
  const ConflictSample* first = nullptr;
  const ConflictSample* last = nullptr;
  for (const auto& s : samples) {
    if (core::Hypot(s.vehicle_vx_mps, s.vehicle_vy_mps) < config_.maneuver_speed_mps) continue;
    if (first == nullptr) first = &s;
    last = &s;
  }
  c.maneuver = "unknown";
  if (first != nullptr && last != first) {
    const double cross =
        first->vehicle_vx_mps * last->vehicle_vy_mps - first->vehicle_vy_mps * last->vehicle_vx_mps;
    const double dot =
        first->vehicle_vx_mps * last->vehicle_vx_mps + first->vehicle_vy_mps * last->vehicle_vy_mps;
    const double turn_deg = std::atan2(cross, dot) * kRadToDeg;  // > 0: counter-clockwise
    c.maneuver = std::fabs(turn_deg) < config_.maneuver_turn_deg ? "straight"
                 : turn_deg > 0                                  ? "left"
                                                                 : "right";
  }
  if (o.maneuver) c.maneuver = core::ManeuverName(*o.maneuver);

  // PET: observed when both passed the conflict point, else the engine's prediction.
  c.pet_s = o.predicted_pet_s;
  if (c.point_x_m && c.point_y_m) {
    const cv::Point2d point(*c.point_x_m, *c.point_y_m);
    double best_ped = config_.pet_radius_m, best_veh = config_.pet_radius_m;
    int64_t t_ped = -1, t_veh = -1;
    for (const auto& s : samples) {
      if (s.pedestrian_x_m && s.pedestrian_y_m) {
        const double d = core::Hypot(*s.pedestrian_x_m - point.x, *s.pedestrian_y_m - point.y);
        if (d <= best_ped) best_ped = d, t_ped = s.t_unix_ms;
      }
      if (s.vehicle_x_m && s.vehicle_y_m) {
        const double d = core::Hypot(*s.vehicle_x_m - point.x, *s.vehicle_y_m - point.y);
        if (d <= best_veh) best_veh = d, t_veh = s.t_unix_ms;
      }
    }
    if (t_ped >= 0 && t_veh >= 0) c.pet_s = std::fabs(static_cast<double>(t_veh - t_ped)) / 1000;
  }
  ++stats_.conflicts_finished;
  out->conflicts.push_back(std::move(o.c));
}

void ConflictRecorder::Count(const core::FrameResult& r, int64_t unix_ms, RecorderOutput* out) {
  const int64_t start = FloorDiv(unix_ms, kCountBucketMs) * kCountBucketMs;
  if (start != bucket_.start_ms) {
    if (bucket_.start_ms != -1) CloseBucket(out);
    bucket_ = Bucket{};
    bucket_.start_ms = start;
  }
  const auto& cws = config_.crosswalks;
  std::map<int64_t, std::deque<std::pair<int64_t, cv::Point2d>>> seen;
  for (const auto& p : r.pedestrians) {
    bucket_.pedestrians.insert(p.track_id);
    if (!p.ground_m) continue;
    // Walking speed from the ground points of the last second (the pipeline's velocity is 0 in
    // the pcnc feature mode).
    auto& h = history_[p.track_id];
    h.emplace_back(unix_ms, *p.ground_m);
    while (h.size() > 2 && unix_ms - h[1].first >= 1000) h.pop_front();
    double speed = 0;
    if (const int64_t dt = unix_ms - h.front().first; dt >= 400) {
      speed = core::Norm(*p.ground_m - h.front().second) * 1000.0 / static_cast<double>(dt);
    }
    seen[p.track_id] = std::move(h);
    const bool walking = speed >= config_.walking_speed_mps;
    for (size_t i = 0; i < cws.size(); ++i) {
      if (!core::PointInPolygon(cws[i].polygon_m, *p.ground_m)) continue;
      auto& n = bucket_.ped_inside[{i, p.track_id}];
      ++n.first;
      if (walking) ++n.second;
    }
  }
  history_ = std::move(seen);  // only the pedestrians of this frame: bounded
  std::set<int64_t> fused;
  for (const auto& v : r.vehicles) {
    bucket_.vehicles.insert(v.id);
    if (v.fused_track_id >= 0) fused.insert(v.fused_track_id);
    for (size_t i = 0; i < cws.size(); ++i) {
      if (core::PointInPolygon(cws[i].polygon_m, v.position_m))
        ++bucket_.veh_inside[{i, v.id}].first;
    }
  }
  // Without a ground plane the warning stage sees no vehicles: the confirmed vehicle tracks.
  for (const auto& t : r.tracks) {
    if (IsVehicleClass(t.cls) && t.state == core::TrackState::kConfirmed && !fused.count(t.id)) {
      bucket_.vehicles.insert(t.id);
    }
  }
}

void ConflictRecorder::CloseBucket(RecorderOutput* out) {
  const auto& cws = config_.crosswalks;
  std::vector<CountRow> rows(cws.size() + 1);
  for (size_t i = 0; i < rows.size(); ++i) {
    rows[i].rsu_id = config_.rsu_id;
    rows[i].camera = config_.camera;
    rows[i].bucket_unix_ms = bucket_.start_ms;
    rows[i].crosswalk_id = i == 0 ? "" : cws[i - 1].id;
  }
  rows[0].pedestrians = static_cast<int64_t>(bucket_.pedestrians.size());
  rows[0].vehicles = static_cast<int64_t>(bucket_.vehicles.size());
  for (const auto& [key, n] : bucket_.ped_inside) {
    CountRow& row = rows[key.first + 1];
    if (n.first >= config_.crosswalk_min_frames) ++row.pedestrians;
    if (n.second >= config_.crosswalk_min_frames) ++row.crossings, ++rows[0].crossings;
  }
  for (const auto& [key, n] : bucket_.veh_inside) {
    if (n.first >= 1) ++rows[key.first + 1].vehicles;
  }
  for (auto& row : rows) out->counts.push_back(std::move(row));
}

void ConflictRecorder::Finish(int64_t end_unix_ms, RecorderOutput* out) {
  for (auto& [id, o] : open_) Finalise(o, end_unix_ms, out);
  open_.clear();
  if (bucket_.start_ms != -1) CloseBucket(out);
  bucket_ = Bucket{};
}

}  // namespace p2cws::analytics
