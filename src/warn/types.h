// Inputs and outputs of the collision-warning engine (warn/engine.h): the site geometry in metres,
// per-tick observations of pedestrians and vehicles, and the warning events it emits.
//
// Frame: the site's ground plane, metres, x east, y north (the same frame as core/geo.h's local
// tangent plane). Time: int64 microseconds (`t_us`) on the caller's clock. Headings: compass
// degrees, clockwise from north (+y), as vehicle reports and ETSI messages give them.
//
// Plain structs, no behaviour except the names of the enums.
#pragma once

#include <cstdint>
#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry2d.h"

namespace p2cws::warn {

// --- Site ---------------------------------------------------------------------------------------
// Exactly the scenario file's `site:` section (docs/WARNINGS.md).
struct Crosswalk {
  std::string id;
  core::Polygon2d polygon_m;
};
struct Road {
  std::string id;
  core::Polygon2d polygon_m;
};
// A directed lane: its centre-line in the driving direction.
struct Lane {
  std::string id;
  core::Polyline2d centerline_m;
  double width_m = 3.5;
};
struct SiteGeometry {
  std::vector<Crosswalk> crosswalks;
  std::vector<Road> roads;
  std::vector<Lane> lanes;
};

// --- Observations -------------------------------------------------------------------------------
// The intention model's P(the pedestrian crosses within horizon_s).
struct CrossingProbability {
  double horizon_s = 1.5;
  double p = 0;
};

struct PedestrianObservation {
  int64_t id = -1;
  int64_t t_us = 0;
  cv::Point2d position_m;  // ground contact point (between the feet)
  // Position noise, one sigma, metres (isotropic); `covariance_m2` replaces it when set.
  double sigma_m = 0.3;
  std::optional<cv::Matx22d> covariance_m2;
  std::vector<CrossingProbability> p_cross;  // empty: intention unknown
};

struct VehicleObservation {
  int64_t id = -1;
  int64_t t_us = 0;
  cv::Point2d position_m;  // centre of the footprint
  double sigma_m = 0.3;
  std::optional<cv::Matx22d> covariance_m2;
  std::optional<double> length_m, width_m;  // footprint; EngineConfig's defaults when absent
  // Measured by the vehicle itself (OBU / CAM): fused with the engine's own estimate as a
  // velocity measurement (sigmas in EngineConfig). Heading is used only together with a speed.
  std::optional<double> speed_mps;
  std::optional<double> heading_deg;  // compass, clockwise from north
};

// Everything known at one decision time. Each observation carries its own t_us (<= t_us of the
// tick; OBU reports arrive asynchronously); the engine decides at the tick's t_us.
struct TickInput {
  int64_t t_us = 0;
  std::vector<PedestrianObservation> pedestrians;
  std::vector<VehicleObservation> vehicles;
};

// --- Outputs ------------------------------------------------------------------------------------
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

// One decision about one (pedestrian, vehicle) pair. `kNew` when a conflict is first issued,
// `kUpdate` at the re-issue rate and on every level change, `kCancel` once when it clears (or an
// object is lost); the conflict id is the same on all of them.
struct WarningEvent {
  EventKind kind = EventKind::kNew;
  uint64_t conflict_id = 0;
  int64_t t_us = 0;          // the decision time = the timestamp of the observations it used
  std::string crosswalk_id;  // empty when the conflict is not at a crosswalk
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
  Level level = Level::kNone;  // kNone only on cancel events
  std::string reason;          // cancel: "cleared", "pedestrian lost", "vehicle lost"
};

}  // namespace p2cws::warn
