// The rows of the conflict record (docs/ANALYTICS.md, schema version 1) as value types: one
// conflict, its 100 ms samples, one 15-minute count, one camera. The JSON of a conflict is the
// MQTT `<prefix>/conflicts` payload (docs/schemas/conflict.schema.json): the row's columns,
// NULL as null.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/warning.h"

namespace p2cws::analytics {

struct ConflictSample {
  int64_t t_unix_ms = 0;
  core::Level level = core::Level::kNone;
  std::optional<double> ttc_s, min_distance_m;
  std::optional<double> pedestrian_x_m, pedestrian_y_m, vehicle_x_m, vehicle_y_m;
  std::optional<double> vehicle_speed_mps, pedestrian_speed_mps, p_cross;
  // Not stored: the vehicle's direction of travel (from the engine's filtered velocity), for
  // the manoeuvre.
  double vehicle_vx_mps = 0, vehicle_vy_mps = 0;
};

struct ConflictRecord {
  std::string rsu_id, camera;
  uint64_t conflict_id = 0;
  std::optional<std::string> crosswalk_id, lane_id;
  std::string maneuver = "unknown";  // straight | left | right | unknown
  int64_t pedestrian_id = -1, vehicle_id = -1;
  std::string vehicle_source = "camera";  // camera | obu | fused | cam
  std::string vehicle_class = "unknown";  // car | bus | truck | cyclist | unknown
  int64_t start_unix_ms = 0, end_unix_ms = 0;
  core::Level max_level = core::Level::kAdvisory;
  std::optional<double> min_ttc_s, pet_s, min_distance_m;
  std::optional<double> vehicle_speed_mps, pedestrian_speed_mps, p_cross_max;
  std::optional<double> point_x_m, point_y_m;
  std::optional<std::string> clip;
};

// A finished conflict and its samples, as the store writes them.
struct FinishedConflict {
  ConflictRecord record;
  std::vector<ConflictSample> samples;
};

struct CountRow {
  std::string rsu_id, camera;
  int64_t bucket_unix_ms = 0;
  std::string crosswalk_id;  // "": the whole view
  int64_t pedestrians = 0, vehicles = 0, crossings = 0;
};

struct CameraRow {
  std::string rsu_id, camera;
  int64_t updated_unix_ms = 0;
  int width_px = 0, height_px = 0;
  std::vector<uint8_t> image_jpeg;        // empty: none
  std::optional<nlohmann::json> px_to_m;  // 3x3 row-major
  nlohmann::json site_json = nlohmann::json::object();
};

constexpr int64_t kCountBucketMs = 15 * 60 * 1000;

// The row as JSON (MQTT payload): every column by name, NULL as null, levels by name.
nlohmann::json ToJson(const ConflictRecord& r);

}  // namespace p2cws::analytics
