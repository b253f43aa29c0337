// Collision-warning decisions as value types (docs/WARNINGS.md): what the warning engine
// (src/warn) emits and the publishers (JSON Lines, MQTT, V2X DENM, dashboard) consume.
// Frame: the site's ground plane, metres, x east, y north; time: int64 microseconds.
#pragma once

#include <cstdint>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>

namespace p2cws::core {

enum class Level { kNone = 0, kAdvisory = 1, kWarning = 2, kImminent = 3 };
enum class EventKind { kNew, kUpdate, kCancel };
const char* LevelName(Level level);         // "none", "advisory", "warning", "imminent"
const char* EventKindName(EventKind kind);  // "new", "update", "cancel"

// How the pedestrian was predicted for the decision.
enum class PedestrianHypothesis {
  kMoving,    // at its current velocity
  kStanding,  // stays where it is
  kStarting,  // standing now, P(crossing) >= p_enter: starts crossing now at start_speed_mps
};
const char* HypothesisName(PedestrianHypothesis h);  // "moving", "standing", "starting"

// How the vehicle was predicted for the decision: the lane-graph hypothesis (a route whose
// heading turns by 30 degrees or more to the left / right) or straight on.
enum class Maneuver { kStraight, kLeft, kRight };
const char* ManeuverName(Maneuver m);  // "straight", "left", "right"

// One decision about one (pedestrian, vehicle) pair. `kNew` when a conflict is first issued,
// `kUpdate` at the re-issue rate and on every level change, `kCancel` once when it clears (or an
// object is lost); the conflict id is the same on all of them.
struct WarningEvent {
  EventKind kind = EventKind::kNew;
  uint64_t conflict_id = 0;
  int64_t t_us = 0;          // the decision time = the timestamp of the observations it used
  std::string crosswalk_id;  // empty when the conflict is not at a crosswalk
  std::string lane_id;       // the lane the vehicle was matched to (empty: none); not in JSON
  int64_t pedestrian_id = -1, vehicle_id = -1;
  cv::Point2d pedestrian_position_m, vehicle_position_m;  // filtered, at t_us
  cv::Point2d pedestrian_velocity_mps, vehicle_velocity_mps;
  double vehicle_speed_mps = 0;
  int64_t conflict_t_us = 0;  // predicted time of the conflict
  cv::Point2d conflict_point_m;
  double time_to_conflict_s = 0;  // conflict_t_us - t_us, seconds
  double min_distance_m = 0;      // predicted closest gap between the footprints (>= 0)
  std::optional<double> pet_s;    // predicted post-encroachment time at the crossing point
  std::optional<double> p_cross;  // the P(crossing) the decision used; none when unknown
  PedestrianHypothesis hypothesis = PedestrianHypothesis::kMoving;
  Maneuver maneuver = Maneuver::kStraight;  // the vehicle hypothesis that decided (see below)
  double maneuver_p = 1;                    // its probability
  bool red_light_runner = false;            // the vehicle cannot stop for its red
  Level level = Level::kNone;               // kNone only on cancel events
  std::string reason;                       // cancel: "cleared", "pedestrian lost", "vehicle lost"
  std::string vehicle_label;                // an OBU vehicle's station id ("" for a camera track)
  // The pedestrian's track was unconfirmed (tentative) at the decision: the level is then at
  // most kWarning (docs/WARNINGS.md, "Tentative pedestrians").
  bool tentative = false;
};

// Whether `maneuver` is the engine's hypothesis: the vehicle was matched to a lane (`lane_id`
// set) and predicted along it (its routes through the lane graph, or the lane's own turn).
// Without a lane it is predicted along its heading and `maneuver` is only the default, straight.
bool HasLaneManeuver(const WarningEvent& e);

}  // namespace p2cws::core
