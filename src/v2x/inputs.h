// What the V2X stage is fed: plain structs the service maps the warning engine's conflicts and
// the tracker's objects onto, and where the RSU is. No dependency on src/warn or src/track.
//
// Frames and times: positions are site metres (x east, y north, origin = RsuReference::
// site_origin); times are UTC microseconds since the Unix epoch (its_time.h).
//
//   RsuReference ref;  ref.site_origin = {48.137154, 11.576124, 520.0};
//   RsuGeo geo(ref);                                  // throws core::Error for a bad origin
//   ReferencePosition p = geo.ToReferencePosition({12.5, -3.0}, 0.5);   // metres, 95 % radius
#pragma once

#include <cstdint>
#include <limits>
#include <opencv2/core/types.hpp>

#include "core/geo.h"
#include "v2x/its_container.h"

namespace p2cws::v2x {

constexpr double kUnavailable = std::numeric_limits<double>::quiet_NaN();

// The warning engine's levels (docs/WARNINGS.md: advisory up to 6 s, warning, imminent).
enum class HazardLevel { kAdvisory = 0, kWarning = 1, kImminent = 2 };

// One decision of the warning engine about one pedestrian-vehicle conflict.
struct HazardEvent {
  enum class Kind { kNew, kUpdate, kCancel };
  uint64_t conflict_id = 0;  // stable while the conflict lasts
  Kind kind = Kind::kNew;
  int64_t t_us = 0;                          // UTC of the observation the decision was made on
  cv::Point2d position_m;                    // predicted conflict point, site metres
  double time_to_conflict_s = kUnavailable;  // informational: DENM V1.3.1 has no field for it
  HazardLevel level = HazardLevel::kWarning;
  double position_uncertainty_m = kUnavailable;  // 95 % radius of the conflict point
  double confidence = kUnavailable;              // 0..1 (e.g. P(crossing)) -> informationQuality
  double pedestrian_speed_mps = kUnavailable;    // -> DENM eventSpeed
  double pedestrian_heading_deg = kUnavailable;  // compass degrees -> eventPositionHeading
};

// One object the camera perceives now.
struct PerceivedObject {
  enum class Class { kPedestrian, kCyclist, kVehicle, kUnknown };
  uint64_t id = 0;  // tracker id, stable while tracked
  Class object_class = Class::kPedestrian;
  int64_t t_us = 0;  // UTC of the measurement
  cv::Point2d position_m;
  cv::Point2d velocity_mps;                // site frame
  double position_sigma_m = kUnavailable;  // 1-sigma of each coordinate
  double confidence = kUnavailable;        // detection confidence 0..1
  double length_m = kUnavailable;          // vehicles: footprint along / across the heading
  double width_m = kUnavailable;
};

inline bool IsPerson(PerceivedObject::Class c) {
  return c == PerceivedObject::Class::kPedestrian || c == PerceivedObject::Class::kCyclist;
}

// Where the RSU and the site are on the globe.
struct RsuReference {
  core::GeoPosition site_origin;     // WGS84 of the site's metre origin (alt: ellipsoid height)
  cv::Point2d rsu_position_m{0, 0};  // the RSU reference position (DENM/CPM origin), site metres
  double altitude_m = kUnavailable;  // RSU altitude above the ellipsoid (CPM reference); NaN n/a
};

// Site metres <-> ETSI wire positions.
class RsuGeo {
 public:
  explicit RsuGeo(const RsuReference& ref);
  const RsuReference& reference() const { return ref_; }
  // ReferencePosition of a site point; `uncertainty_m` is the 95 % radius (NaN: unavailable).
  // Its altitude is "unavailable" (the ground height of a site point is not known).
  ReferencePosition ToReferencePosition(const cv::Point2d& xy_m, double uncertainty_m) const;
  ReferencePosition RsuPosition() const { return rsu_position_; }
  core::GeoPosition ToGeo(const cv::Point2d& xy_m) const { return site_.ToGeo(xy_m); }

 private:
  RsuReference ref_;
  core::LocalTangentPlane site_;
  ReferencePosition rsu_position_;
};

// Wire helpers (round to the DE's unit, clamp to its valid range).
int32_t LatitudeWire(double lat_deg);
int32_t LongitudeWire(double lon_deg);
Speed SpeedWire(double speed_mps);                // unavailable for NaN
Heading HeadingWire(double heading_compass_deg);  // unavailable for NaN

}  // namespace p2cws::v2x
