#include "warn/event_json.h"

namespace p2cws::warn {
namespace {
nlohmann::json Xy(const cv::Point2d& p) { return {p.x, p.y}; }
}  // namespace

nlohmann::json EventToJson(const WarningEvent& e) {
  nlohmann::json j;
  j["kind"] = EventKindName(e.kind);
  j["conflict_id"] = e.conflict_id;
  j["t_us"] = e.t_us;
  j["level"] = LevelName(e.level);
  j["crosswalk"] =
      e.crosswalk_id.empty() ? nlohmann::json(nullptr) : nlohmann::json(e.crosswalk_id);
  j["pedestrian"] = {{"id", e.pedestrian_id},
                     {"position_m", Xy(e.pedestrian_position_m)},
                     {"velocity_mps", Xy(e.pedestrian_velocity_mps)}};
  j["vehicle"] = {{"id", e.vehicle_id},
                  {"position_m", Xy(e.vehicle_position_m)},
                  {"velocity_mps", Xy(e.vehicle_velocity_mps)},
                  {"speed_mps", e.vehicle_speed_mps}};
  j["conflict"] = {{"t_us", e.conflict_t_us},
                   {"point_m", Xy(e.conflict_point_m)},
                   {"time_to_conflict_s", e.time_to_conflict_s},
                   {"min_distance_m", e.min_distance_m},
                   {"pet_s", e.pet_s ? nlohmann::json(*e.pet_s) : nlohmann::json(nullptr)}};
  j["p_cross"] = e.p_cross ? nlohmann::json(*e.p_cross) : nlohmann::json(nullptr);
  j["hypothesis"] = HypothesisName(e.hypothesis);
  j["maneuver"] = ManeuverName(e.maneuver);
  j["maneuver_p"] = e.maneuver_p;
  if (e.red_light_runner) j["red_light_runner"] = true;
  j["tentative"] = e.tentative;
  if (e.kind == EventKind::kCancel) j["reason"] = e.reason;
  if (!e.vehicle_label.empty()) j["vehicle"]["label"] = e.vehicle_label;
  return j;
}

}  // namespace p2cws::warn
