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
#include "core/warning.h"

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
  // An unconfirmed detection track: its conflicts are issued at most at level `warning`.
  bool tentative = false;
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
  std::optional<double> heading_compass_deg;  // compass, clockwise from north
};

// Everything known at one decision time. Each observation carries its own t_us (<= t_us of the
// tick; OBU reports arrive asynchronously); the engine decides at the tick's t_us.
struct TickInput {
  int64_t t_us = 0;
  std::vector<PedestrianObservation> pedestrians;
  std::vector<VehicleObservation> vehicles;
};

// --- Outputs ---------------------------------------------------------------------------------
// The events are core types (core/warning.h): the pipeline's FrameResult carries them to the
// publishers without their reaching into this stage.
using core::EventKind;
using core::EventKindName;
using core::HypothesisName;
using core::Level;
using core::LevelName;
using core::PedestrianHypothesis;
using core::WarningEvent;

}  // namespace p2cws::warn
