#include "analytics/conflict_record.h"

namespace p2cws::analytics {
namespace {
template <typename T>
nlohmann::json Opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json ToJson(const ConflictRecord& r) {
  return {{"conflict_id", r.conflict_id},
          {"rsu_id", r.rsu_id},
          {"camera", r.camera},
          {"crosswalk_id", Opt(r.crosswalk_id)},
          {"lane_id", Opt(r.lane_id)},
          {"maneuver", r.maneuver},
          {"pedestrian_id", r.pedestrian_id},
          {"vehicle_id", r.vehicle_id},
          {"vehicle_source", r.vehicle_source},
          {"vehicle_class", r.vehicle_class},
          {"start_unix_ms", r.start_unix_ms},
          {"end_unix_ms", r.end_unix_ms},
          {"max_level", core::LevelName(r.max_level)},
          {"min_ttc_s", Opt(r.min_ttc_s)},
          {"pet_s", Opt(r.pet_s)},
          {"min_distance_m", Opt(r.min_distance_m)},
          {"vehicle_speed_mps", Opt(r.vehicle_speed_mps)},
          {"pedestrian_speed_mps", Opt(r.pedestrian_speed_mps)},
          {"p_cross_max", Opt(r.p_cross_max)},
          {"point_x_m", Opt(r.point_x_m)},
          {"point_y_m", Opt(r.point_y_m)},
          {"clip", Opt(r.clip)}};
}

}  // namespace p2cws::analytics
