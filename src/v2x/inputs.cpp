#include "v2x/inputs.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace p2cws::v2x {

namespace {
// Rounds to the nearest integer within [lo, hi] (NaN -> lo); clamps before rounding so huge
// values never overflow lround.
int Clamp(double v, int lo, int hi) {
  if (!(v >= lo)) return lo;
  if (v >= hi) return hi;
  return static_cast<int>(std::lround(v));
}
}  // namespace

int32_t LatitudeWire(double lat_deg) { return Clamp(lat_deg * 1e7, -900000000, 900000000); }
int32_t LongitudeWire(double lon_deg) { return Clamp(lon_deg * 1e7, -1800000000, 1800000000); }

Speed SpeedWire(double speed_mps) {
  Speed s;
  if (std::isfinite(speed_mps)) {
    s.value = Clamp(speed_mps * 100.0, 0, 16382);  // 16383 means unavailable
  }
  return s;
}

Heading HeadingWire(double heading_compass_deg) {
  Heading h;
  if (std::isfinite(heading_compass_deg)) {
    double d = std::fmod(heading_compass_deg, 360.0);
    if (d < 0) d += 360.0;
    h.value = Clamp(d * 10.0, 0, 3600) % 3600;
  }
  return h;
}

RsuGeo::RsuGeo(const RsuReference& ref) : ref_(ref), site_(ref.site_origin) {
  if (!core::ValidGeoPosition(ref.site_origin)) {
    throw core::Error("v2x: RSU site origin latitude/longitude invalid");
  }
  rsu_position_ = ToReferencePosition(ref.rsu_position_m, kUnavailable);
  if (std::isfinite(ref.altitude_m)) {
    rsu_position_.altitude = Clamp(ref.altitude_m * 100.0, -100000, 800000);
  }
}

ReferencePosition RsuGeo::ToReferencePosition(const cv::Point2d& xy_m, double uncertainty_m) const {
  const core::GeoPosition g = site_.ToGeo(xy_m);
  ReferencePosition p;
  p.latitude = LatitudeWire(g.lat_deg);
  p.longitude = LongitudeWire(g.lon_deg);
  if (std::isfinite(uncertainty_m) && uncertainty_m >= 0) {
    // A circle: both semi-axes the radius, orientation north (any value describes a circle).
    const int cm = Clamp(uncertainty_m * 100.0, 0, 4094);  // 4094: outOfRange
    p.semi_major_confidence = cm;
    p.semi_minor_confidence = cm;
    p.semi_major_orientation = 0;
  }
  return p;  // altitude unavailable: site points are on the ground plane, height unknown
}

}  // namespace p2cws::v2x
