// What the road-side unit publishes (docs/MQTT.md; JSON Schemas in docs/schemas/): warnings and
// their cancels, the object list the camera (and the OBUs) see, and the unit's status. Plain
// structs that the runtime fills from the pipeline's FrameResult and the warning engine's
// events; ToJson gives the exact wire payload.
//
// Contract
//   Inputs : filled structs; optional numbers use NaN for "unknown" (written as JSON null).
//   Outputs: nlohmann::json payloads, keys in snake_case with units in their names.
//   Errors : none (ToJson never throws: ids and labels are ASCII by construction upstream, and
//            dumping uses the replace error handler).
//
// Example
//   WarningMessage w;
//   w.conflict_id = "cw1-p12-v7"; w.kind = WarningKind::kNew; w.level = WarningLevel::kWarning;
//   w.pedestrian_id = 12; w.vehicle_id = "7"; w.time_to_conflict_s = 2.1; ...
//   std::string payload = ToJson(w).dump();
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "core/types.h"

namespace p2cws::service {

constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

// Message kind of a conflict's life-cycle: the first message, each re-issue at 10 Hz, the end.
enum class WarningKind : uint8_t { kNew = 0, kUpdate, kCancel };
// Levels of the warning engine (docs/WARNINGS.md): advisory (<= 6 s), warning
// (<= T_warn(v)), imminent (<= 1.2 s + v / 8).
enum class WarningLevel : uint8_t { kAdvisory = 0, kWarning, kImminent };
const char* WarningKindName(WarningKind k);    // "new" | "update" | "cancel"
const char* WarningLevelName(WarningLevel l);  // "advisory" | "warning" | "imminent"

// One decision of the warning engine for one (pedestrian, vehicle) conflict (docs/WARNINGS.md).
struct WarningMessage {
  std::string conflict_id;  // stable while the conflict lasts; the de-duplication key
  WarningKind kind = WarningKind::kNew;
  WarningLevel level = WarningLevel::kAdvisory;
  std::string crosswalk_id;                      // "" when not at a crosswalk
  int pedestrian_id = -1;                        // camera track id
  cv::Point2d pedestrian_m{kUnknown, kUnknown};  // site metres (x east, y north)
  std::string vehicle_id;  // camera track id ("cam-5") or OBU station id ("obu-17")
  cv::Point2d vehicle_m{kUnknown, kUnknown};
  double conflict_in_s = kUnknown;  // predicted conflict time, seconds after the observation
  cv::Point2d conflict_point_m{kUnknown, kUnknown};
  double time_to_conflict_s = kUnknown;  // the vehicle's time to the conflict zone
  double p_crossing = kUnknown;          // the intention model's P(crossing), [0,1]
  std::string maneuver = "straight";     // the vehicle hypothesis: straight | left | right
  bool red_light_runner = false;         // the vehicle cannot stop for its red
  int64_t observation_t_us = 0;          // source time of the frame the decision was made on
  // Filled by the runtime / publisher, not the warning engine:
  int64_t capture_steady_us = 0;  // monotonic arrival stamp of that frame (glass time)
  int64_t seq = 0;                // per conflict id, 0 for its first message; set by the publisher
  int64_t issued_unix_ms = 0;     // wall clock when handed to the publisher
  int64_t expires_unix_ms = 0;    // wall clock after which the message must be ignored
};
nlohmann::json ToJson(const WarningMessage& w);

// The objects of one frame (QoS 0, at most objects_rate_hz).
struct PedestrianObject {
  int id = -1;  // track id
  core::BoxTlwhPx box_px;
  cv::Point2d position_m{kUnknown, kUnknown};  // ground plane, when the site has a homography
  double speed_mps = kUnknown;
  double heading_compass_deg = kUnknown;  // walking direction (compass), when moving >= 0.3 m/s
  double p_crossing = kUnknown;
  std::string crosswalk_id;  // nearest crosswalk, "" if none
};
struct VehicleObject {
  std::string id;      // "cam-<track>" or "obu-<station>"
  std::string source;  // "camera" | "obu" | "fused"
  core::ObjectClass cls = core::ObjectClass::kCar;
  cv::Point2d position_m{kUnknown, kUnknown};
  double speed_mps = kUnknown;
  double heading_compass_deg = kUnknown;  // compass
  int camera_track_id = -1;               // the camera track (camera / fused), -1 for OBU-only
};
struct ObjectList {
  int64_t frame_index = 0;
  int64_t observation_t_us = 0;
  int64_t unix_ms = 0;
  std::vector<PedestrianObject> pedestrians;
  std::vector<VehicleObject> vehicles;
};
nlohmann::json ToJson(const ObjectList& o);
// One object as in the object list (also the dashboard's /api/state).
nlohmann::json ToJson(const PedestrianObject& p);
nlohmann::json ToJson(const VehicleObject& v);

// JSON number or null for NaN / inf.
nlohmann::json NumberOrNull(double v);

}  // namespace p2cws::service
