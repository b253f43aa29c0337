// Conflict geometry between one predicted pedestrian and one predicted vehicle, and the warning
// level of a conflict.
//
// Shapes: the pedestrian is a disk (radius pedestrian_radius_m), the vehicle its footprint
// rectangle (length along its heading, width across), centred on its position.
//
// A pair is in conflict (docs/WARNINGS.md, "Conflicts") when, within the horizon,
//   * the predicted shapes come closer than sep_m at the same time (for a vehicle predicted to
//     be at rest after braking: closer than max(sep_m, stop_margin_m), so a vehicle that stops
//     >= 1 m short of the pedestrian is no conflict), or
//   * the post-encroachment time at a point of the pedestrian's path that the vehicle's
//     footprint will cover is below pet_serious_s. PET (Allen, Shin, Cooper 1978): the time
//     between the first road user leaving the conflict point and the second one reaching it;
//     here, for each predicted pedestrian position, the gap between the pedestrian's time there
//     and the interval during which the (disk-inflated) footprint covers it; the smallest gap.
// An issued conflict is kept ("holds") while the gap is below sep_clear_m or PET below
// pet_clear_s (a vehicle that will have passed more than 2 s before the pedestrian arrives
// clears it).
//
// The conflict time is the first sample of the distance criterion, or the time the vehicle
// reaches the PET point; the vehicle's time to it decides the level.
#pragma once

#include <opencv2/core/types.hpp>
#include <optional>

#include "warn/config.h"
#include "warn/kinematics.h"
#include "warn/types.h"

namespace p2cws::warn {

struct Footprint {
  cv::Point2d center_m;
  cv::Point2d heading{1, 0};  // unit, along the length
  double length_m = 4.5, width_m = 1.8;
};

// Distance from p to the rectangle (0 inside or on it).
double DistancePointFootprint(const cv::Point2d& p, const Footprint& f);
// Gap between a disk and the rectangle: max(0, distance of the centre - radius).
double GapDiskFootprint(const cv::Point2d& center, double radius_m, const Footprint& f);

struct PairAssessment {
  bool conflict = false;       // the strict criteria above
  bool hold = false;           // the relaxed criteria (keeps an issued conflict)
  bool has_candidate = false;  // a future time / point exists (an overlap within the horizon)
  double min_distance_m = 0;   // smallest predicted gap over the horizon
  // Smallest gap up to pet_clear_s (+ one step); none when the footprint covers no point of
  // the pedestrian's path within that time of the pedestrian (or at all).
  std::optional<double> pet_s;
  double conflict_time_s = 0;  // from now
  cv::Point2d conflict_point_m;
  cv::Point2d vehicle_at_conflict_m;
};

// `vehicle_length_m` / `vehicle_width_m` give the footprint along each sample's heading.
PairAssessment AssessPair(const Trajectory& pedestrian, const Trajectory& vehicle,
                          double vehicle_length_m, double vehicle_width_m,
                          const EngineConfig& config);

// The level for a vehicle at speed v whose time to the conflict is ttc_s: imminent when
// ttc <= ImminentTimeS(v), warning when <= WarningTimeS(v), advisory when <= advisory_s.
Level LevelFor(double ttc_s, double speed_mps, const EngineConfig& config);

}  // namespace p2cws::warn
