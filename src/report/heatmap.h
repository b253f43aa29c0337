// Conflict-point heatmaps (PNG): on the camera's image, and on a bird's-eye view of the ground
// plane in site metres (docs/ANALYTICS.md, "The report").
//
//   Camera image: each point (site metres) mapped to pixels with the inverse of the camera's
//     px_to_m homography, a Gaussian splat per point, the normalised density colour-mapped and
//     blended over the image (transparent where there is none), the crosswalk polygons drawn.
//   Bird's-eye view: a metres grid (x east to the right, y north up) covering the crosswalks,
//     lanes and points with a margin, at px_per_m; the camera image warped onto it through the
//     ground plane (cv::warpPerspective with grid <- metres <- pixels), everything beyond the
//     camera's horizon left blank; the same splats in metres, polygons, lanes and a 5 m grid.
//   Without an image or a px_to_m, what can still be drawn is: the bird's-eye view on a plain
//     background; the notes say what was missing.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "report/load.h"

namespace p2cws::report {

struct HeatmapConfig {
  double bev_px_per_m = 20;    // bird's-eye resolution
  double bev_margin_m = 4;     // around the crosswalks, lanes and points
  int bev_max_side_px = 2400;  // px_per_m is lowered so that the longer side stays below this
  double bev_grid_m = 5;       // the metre grid's spacing
  double sigma_m = 0.75;       // Gaussian splat on the bird's-eye view
  double image_sigma_px = 14;  // Gaussian splat on the camera image
  double max_alpha = 0.7;      // the heat colour's opacity where the density is highest
  double empty_extent_m = 20;  // the bird's-eye side when there is nothing to cover
};

// The ground geometry in a cameras row's site_json: {"crosswalks": [{"id", "polygon_m"}],
// "lanes": [{"id", "centerline_m"}]} (a lane's "polygon_m" is drawn too). Points are [x, y].
struct SiteGeometry {
  struct Shape {
    std::string id;
    std::vector<cv::Point2d> points_m;
  };
  std::vector<Shape> crosswalks;
  std::vector<Shape> lanes;
};
// Throws core::Error naming `what` when the text is not JSON of that form.
SiteGeometry ParseSiteJson(const std::string& json, const std::string& what);

// A px_to_m JSON 3x3, row-major: [[a, b, c], [d, e, f], [g, h, i]] or [a, ..., i]. Throws
// core::Error naming `what` when it is not one, or is singular.
cv::Matx33d ParsePxToM(const std::string& json, const std::string& what);

// A camera's ground plane both ways. A homography is defined up to a scale of either sign, so
// which sign of the homogeneous w means "in front of the camera" is taken from the image's
// bottom-centre pixel (always ground in a road-side view).
struct GroundPlane {
  cv::Matx33d px_to_m;
  cv::Matx33d m_to_px;    // the inverse
  double front_sign = 1;  // sign of w (m_to_px * [x, y, 1]) for a point the camera sees
};
GroundPlane MakeGroundPlane(const cv::Matx33d& px_to_m, const cv::Size& image_size);

// Site metres -> image pixels (the inverse homography); nullopt when the point is on or beyond
// the camera's horizon.
std::optional<cv::Point2d> MetresToPixel(const GroundPlane& plane, const cv::Point2d& m);
cv::Point2d PixelToMetres(const GroundPlane& plane, const cv::Point2d& px);

// The bird's-eye raster: pixel (c, r) is at metres (x_min_m + c / px_per_m, y_max_m - r /
// px_per_m) (pixel centres at integer coordinates, as cv::warpPerspective has them).
struct BevGrid {
  double x_min_m = 0, y_max_m = 0, px_per_m = 20;
  int width_px = 0, height_px = 0;
  cv::Matx33d MetresToBev() const;
  cv::Point2d ToBev(const cv::Point2d& m) const;
  cv::Point2d ToMetres(const cv::Point2d& bev_px) const;
};
// Covers `points_m` with the margin (empty_extent_m square around the origin when empty).
BevGrid MakeBevGrid(const std::vector<cv::Point2d>& points_m, const HeatmapConfig& config);

// The camera image warped onto the grid (BGR, black where the camera does not see the ground,
// beyond its horizon included).
cv::Mat WarpToBev(const cv::Mat& image_bgr, const GroundPlane& plane, const BevGrid& grid);

// Sum of Gaussians (sigma_px) at the points over a CV_32F raster of `size`, scaled to max 1.
cv::Mat SplatHeat(const cv::Size& size, const std::vector<cv::Point2d>& points_px, double sigma_px);

// One conflict point to draw: where and how severe (0 advisory, 1 warning, 2 imminent).
struct HeatPoint {
  cv::Point2d m;
  int level = 0;
};

struct CameraHeatmaps {
  std::string image_png;  // file name in the folder; empty: not drawn (no image or no px_to_m)
  std::string bev_png;    // always drawn
  int points_on_image = 0;
  int points_on_bev = 0;
  std::vector<std::string> notes;  // what could not be drawn, and why
};

// Writes `dir`/`stem`_image.png and `dir`/`stem`_bev.png. `camera` may be null (conflicts of a
// camera with no cameras row: the points alone on the bird's-eye view).
CameraHeatmaps WriteCameraHeatmaps(const CameraRow* camera, const std::vector<HeatPoint>& points,
                                   const std::string& dir, const std::string& stem,
                                   const HeatmapConfig& config);

}  // namespace p2cws::report
