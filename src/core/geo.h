// WGS84 latitude/longitude <-> a site's local ground plane in metres (x east, y north), and the
// compass heading convention used by vehicle reports and ETSI messages.
//
// The local frame is the East-North-Up tangent plane at the site's reference position (the
// origin of the site's metre coordinates). Conversion goes through ECEF with the WGS84
// ellipsoid, so it is exact on the tangent plane; for points on the ground a few hundred metres
// from the origin the height of the plane above the ellipsoid is below a centimetre.
//
//   core::LocalTangentPlane ltp({48.137154, 11.576124});
//   cv::Point2d xy = ltp.ToLocalM({48.1372, 11.5762});   // metres east, north
//   core::GeoPosition g = ltp.ToGeo(xy);
#pragma once

#include <opencv2/core/types.hpp>

namespace p2cws::core {

struct GeoPosition {
  double lat_deg = 0;  // WGS84 latitude, degrees north, [-90, 90]
  double lon_deg = 0;  // WGS84 longitude, degrees east, [-180, 180]
  double alt_m = 0;    // height above the ellipsoid, metres
};

// False for NaN or out-of-range latitude / longitude.
bool ValidGeoPosition(const GeoPosition& g);

class LocalTangentPlane {
 public:
  explicit LocalTangentPlane(const GeoPosition& origin);
  const GeoPosition& origin() const { return origin_; }
  // East, north metres of `g` on the origin's tangent plane (its height is dropped).
  cv::Point2d ToLocalM(const GeoPosition& g) const;
  // The geodetic position of the tangent-plane point (x east, y north, up = 0).
  GeoPosition ToGeo(const cv::Point2d& xy_m) const;

 private:
  GeoPosition origin_;
  double ox_, oy_, oz_;  // origin in ECEF, metres
  double sin_lat_, cos_lat_, sin_lon_, cos_lon_;
};

// Compass heading (degrees clockwise from north, [0, 360)) <-> unit direction (x east, y north).
cv::Point2d DirectionFromHeadingDeg(double heading_compass_deg);
double HeadingDegFromDirection(const cv::Point2d& dir);  // 0 for a zero vector

}  // namespace p2cws::core
