#include "core/geo.h"

#include <cmath>

#include "core/geometry2d.h"

namespace p2cws::core {

namespace {
// WGS84 ellipsoid (NIMA TR8350.2).
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;
constexpr double kE2 = kF * (2 - kF);
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

void GeodeticToEcef(const GeoPosition& g, double* x, double* y, double* z) {
  const double lat = g.lat_deg * kDeg, lon = g.lon_deg * kDeg;
  const double n = kA / std::sqrt(1 - kE2 * std::sin(lat) * std::sin(lat));
  *x = (n + g.alt_m) * std::cos(lat) * std::cos(lon);
  *y = (n + g.alt_m) * std::cos(lat) * std::sin(lon);
  *z = (n * (1 - kE2) + g.alt_m) * std::sin(lat);
}

GeoPosition EcefToGeodetic(double x, double y, double z) {
  // Fixed-point iteration on latitude; converges to < 1e-12 rad in a handful of steps for any
  // point near the surface.
  GeoPosition g;
  const double p = core::Hypot(x, y);
  g.lon_deg = std::atan2(y, x) / kDeg;
  double lat = std::atan2(z, p * (1 - kE2)), h = 0;
  for (int i = 0; i < 10; ++i) {
    const double s = std::sin(lat);
    const double n = kA / std::sqrt(1 - kE2 * s * s);
    h = p / std::cos(lat) - n;
    const double next = std::atan2(z, p * (1 - kE2 * n / (n + h)));
    if (std::abs(next - lat) < 1e-14) {
      lat = next;
      break;
    }
    lat = next;
  }
  g.lat_deg = lat / kDeg;
  g.alt_m = h;
  return g;
}
}  // namespace

bool ValidGeoPosition(const GeoPosition& g) {
  return std::isfinite(g.lat_deg) && std::isfinite(g.lon_deg) && std::abs(g.lat_deg) <= 90 &&
         std::abs(g.lon_deg) <= 180;
}

LocalTangentPlane::LocalTangentPlane(const GeoPosition& origin) : origin_(origin) {
  GeodeticToEcef(origin, &ox_, &oy_, &oz_);
  sin_lat_ = std::sin(origin.lat_deg * kDeg);
  cos_lat_ = std::cos(origin.lat_deg * kDeg);
  sin_lon_ = std::sin(origin.lon_deg * kDeg);
  cos_lon_ = std::cos(origin.lon_deg * kDeg);
}

cv::Point2d LocalTangentPlane::ToLocalM(const GeoPosition& g) const {
  double x, y, z;
  GeodeticToEcef({g.lat_deg, g.lon_deg, origin_.alt_m}, &x, &y, &z);
  const double dx = x - ox_, dy = y - oy_, dz = z - oz_;
  const double east = -sin_lon_ * dx + cos_lon_ * dy;
  const double north = -sin_lat_ * cos_lon_ * dx - sin_lat_ * sin_lon_ * dy + cos_lat_ * dz;
  return {east, north};
}

GeoPosition LocalTangentPlane::ToGeo(const cv::Point2d& xy_m) const {
  // The tangent-plane point lies above the ellipsoid; ToLocalM treats positions as ground points
  // at the origin's height. Find the latitude / longitude whose ground point maps to xy_m: start
  // from the plane point and correct by the residual (converges in 2-3 steps to < 1 um).
  cv::Point2d target = xy_m;
  GeoPosition g;
  for (int i = 0; i < 4; ++i) {
    const double e = target.x, n = target.y;
    const double x = ox_ - sin_lon_ * e - sin_lat_ * cos_lon_ * n;
    const double y = oy_ + cos_lon_ * e - sin_lat_ * sin_lon_ * n;
    const double z = oz_ + cos_lat_ * n;
    g = EcefToGeodetic(x, y, z);
    g.alt_m = origin_.alt_m;
    target += xy_m - ToLocalM(g);
  }
  return g;
}

cv::Point2d DirectionFromHeadingDeg(double heading_compass_deg) {
  return {std::sin(heading_compass_deg * kDeg), std::cos(heading_compass_deg * kDeg)};
}

double HeadingDegFromDirection(const cv::Point2d& dir) {
  if (dir.x == 0 && dir.y == 0) return 0;
  double h = std::atan2(dir.x, dir.y) / kDeg;
  if (h < 0) h += 360;
  if (h >= 360) h -= 360;
  return h;
}

}  // namespace p2cws::core
