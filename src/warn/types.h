// Inputs and outputs of the collision-warning engine (warn/engine.h): the site geometry in metres,
// per-tick observations of pedestrians and vehicles, and the warning events it emits.
//
// Frame: the site's ground plane, metres, x east, y north (the same frame as core/geo.h's local
// tangent plane). Time: int64 microseconds (`t_us`) on the caller's clock. Headings: compass
// degrees, clockwise from north (+y), as vehicle reports and ETSI messages give them.
//
// Plain structs, no behaviour except the names of the enums (defined in engine.cpp).
#pragma once

#include <cstdint>
#include <map>
#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry2d.h"
#include "core/types.h"
#include "core/warning.h"

namespace p2cws::warn {

// --- Site ---------------------------------------------------------------------------------------
// Exactly the scenario file's `site:` section (docs/WARNINGS.md).
struct Crosswalk {
  std::string id;
  core::Polygon2d polygon_m;
  std::optional<int> signal_group{};  // the pedestrian signal of this crosswalk (green = walk)
};
struct Road {
  std::string id;
  core::Polygon2d polygon_m;
};
// A directed lane: its centre-line in the driving direction, the lanes a vehicle may continue
// into at its end (the lane graph, core/lane_graph.h), the signal group that governs it and its
// stop line (two points across the lane; default: the lane's end).
struct Lane {
  std::string id;
  core::Polyline2d centerline_m;
  double width_m = 3.5;
  std::vector<std::string> next{};
  std::optional<int> signal_group{};
  core::Polyline2d stop_line_m{};  // empty or 2 points
};
struct SiteGeometry {
  std::vector<Crosswalk> crosswalks;
  std::vector<Road> roads;
  std::vector<Lane> lanes;
  // The signal groups that exist (a scenario's `signals:`): when set, every group a lane or
  // crosswalk names must be one of them. Unset for a live site (SPATEM says which exist).
  std::optional<std::vector<int>> signal_groups;
};

// --- Signals ------------------------------------------------------------------------------------
// A signal group's state (ISO TS 19091 / SAE J2735 MovementPhaseState reduced to what a driver and
// a pedestrian see): red (stop-And-Remain, also flashing red / pedestrian don't walk), amber
// (protected/permissive clearance, pre-movement), green (protected/permissive movement allowed;
// pedestrian walk).
enum class SignalState { kRed, kAmber, kGreen };
const char* SignalStateName(SignalState s);  // "red", "amber", "green"
// "red" | "amber" | "green" -> the state; nullopt for anything else.
std::optional<SignalState> ParseSignalState(const std::string& text);

// One group's state as the engine gets it each tick (from a scenario's `signals:`, a
// `--signals` replay or SPATEM): the state and, when known, the predicted time of its next change.
struct SignalInput {
  SignalState state = SignalState::kRed;
  std::optional<int64_t> next_change_us;  // predicted change (SPATEM likelyTime / minEndTime)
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
  // An unconfirmed detection track: its conflicts are issued at most at level `warning`.
  bool tentative = false;
};

// A vehicle's turn indicator, as a CAM's exteriorLights reports it (core/types.h).
using core::Indicator;
using core::ParseIndicator;  // "none" | "left" | "right"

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
  std::optional<double> heading_compass_deg;  // compass, clockwise from north
  // The direction indicator (CAM exterior lights); nullopt when the vehicle does not report it.
  std::optional<Indicator> indicator;
};

// Everything known at one decision time. Each observation carries its own t_us (<= t_us of the
// tick; OBU reports arrive asynchronously); the engine decides at the tick's t_us.
struct TickInput {
  int64_t t_us = 0;
  std::vector<PedestrianObservation> pedestrians;
  std::vector<VehicleObservation> vehicles;
  // The current state of every signal group known now (absent: unknown; the engine then applies
  // no signal rule for it). The caller holds the states between changes.
  std::map<int, SignalInput> signals;
};

// --- Outputs ---------------------------------------------------------------------------------
// The events are core types (core/warning.h): the pipeline's FrameResult carries them to the
// publishers without their reaching into this stage.
using core::EventKind;
using core::EventKindName;
using core::HypothesisName;
using core::Level;
using core::LevelName;
using core::Maneuver;
using core::ManeuverName;
using core::PedestrianHypothesis;
using core::WarningEvent;

}  // namespace p2cws::warn
