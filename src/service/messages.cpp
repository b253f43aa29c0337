#include "service/messages.h"

#include <chrono>

namespace p2cws::service {

using nlohmann::json;

const char* WarningKindName(WarningKind k) {
  switch (k) {
    case WarningKind::kNew:
      return "new";
    case WarningKind::kUpdate:
      return "update";
    case WarningKind::kCancel:
      return "cancel";
  }
  return "update";
}

const char* WarningLevelName(WarningLevel l) {
  switch (l) {
    case WarningLevel::kAdvisory:
      return "advisory";
    case WarningLevel::kWarning:
      return "warning";
    case WarningLevel::kImminent:
      return "imminent";
  }
  return "advisory";
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

namespace {
json PointOrNull(const cv::Point2d& p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return nullptr;
  return json::array({p.x, p.y});
}
}  // namespace

json ToJson(const WarningMessage& w) {
  return {{"type", "warning"},
          {"conflict_id", w.conflict_id},
          {"seq", w.seq},
          {"kind", WarningKindName(w.kind)},
          {"level", WarningLevelName(w.level)},
          {"crosswalk_id", w.crosswalk_id.empty() ? json(nullptr) : json(w.crosswalk_id)},
          {"pedestrian", {{"id", w.pedestrian_id}, {"position_m", PointOrNull(w.pedestrian_m)}}},
          {"vehicle", {{"id", w.vehicle_id}, {"position_m", PointOrNull(w.vehicle_m)}}},
          {"conflict",
           {{"in_s", NumberOrNull(w.conflict_in_s)}, {"point_m", PointOrNull(w.conflict_point_m)}}},
          {"time_to_conflict_s", NumberOrNull(w.time_to_conflict_s)},
          {"p_crossing", NumberOrNull(w.p_crossing)},
          {"maneuver", w.maneuver},
          {"red_light_runner", w.red_light_runner},
          {"observation_t_us", w.observation_t_us},
          {"issued_unix_ms", w.issued_unix_ms},
          {"expires_unix_ms", w.expires_unix_ms}};
}

json ToJson(const PedestrianObject& p) {
  return {{"id", p.id},
          {"box_px", {p.box_px.x, p.box_px.y, p.box_px.w, p.box_px.h}},
          {"position_m", PointOrNull(p.position_m)},
          {"speed_mps", NumberOrNull(p.speed_mps)},
          {"heading_deg", NumberOrNull(p.heading_compass_deg)},
          {"p_crossing", NumberOrNull(p.p_crossing)},
          {"crosswalk_id", p.crosswalk_id.empty() ? json(nullptr) : json(p.crosswalk_id)}};
}

json ToJson(const VehicleObject& v) {
  return {{"id", v.id},
          {"source", v.source},
          {"class", core::ObjectClassName(v.cls)},
          {"position_m", PointOrNull(v.position_m)},
          {"speed_mps", NumberOrNull(v.speed_mps)},
          {"heading_deg", NumberOrNull(v.heading_compass_deg)},
          {"camera_track_id", v.camera_track_id >= 0 ? json(v.camera_track_id) : json(nullptr)}};
}

json ToJson(const ObjectList& o) {
  json peds = json::array(), vehs = json::array();
  for (const auto& p : o.pedestrians) peds.push_back(ToJson(p));
  for (const auto& v : o.vehicles) vehs.push_back(ToJson(v));
  return {{"type", "objects"},
          {"frame_index", o.frame_index},
          {"observation_t_us", o.observation_t_us},
          {"unix_ms", o.unix_ms},
          {"pedestrians", peds},
          {"vehicles", vehs}};
}

}  // namespace p2cws::service
