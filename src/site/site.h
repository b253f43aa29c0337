// Site model: everything P2CWS knows about one camera's intersection (docs/SITE.md documents
// every key). Loaded once from a YAML file per camera; read by the scene analysis (crosswalk
// entrances, location semantics, road regions), the warning engine (crosswalk / road polygons
// and lanes in metres) and the V2X stack (the WGS84 reference position).
//
// Contract
//   Inputs : a YAML map (the site keys below; other top-level sections such as `detector:` or
//            `warnings:` belong to other stages and are skipped here).
//   Outputs: site::Site, immutable after loading; every polygon checked simple, every point
//            inside the image, the ground-plane homography fitted with its reprojection error.
//   Errors : core::Error "FILE:LINE: KEY: what is wrong", e.g.
//            "sites/a.yaml:14: crosswalks[0].polygon_px: is self-intersecting: edges 0-1 and 2-3
//            cross". Unknown keys are errors (a typo must not silently drop a crosswalk).
//
// Example (sites/vtest.yaml has a full one):
//   image_size_px: [768, 576]
//   crosswalks:
//     - id: cw1
//       entrance_px: [[310, 330], [420, 325]]     # as clicked: order matters in `pcnc` mode
//       polygon_px: [[300, 330], [430, 325], [470, 420], [280, 430]]
//   regions:
//     - {label: road, ade20k: 6, polygon_px: [[0, 300], [768, 290], [768, 450], [0, 470]]}
//   ground_plane:
//     points: [{px: [100, 400], m: [0, 0]}, {px: [600, 400], m: [12, 0]}, ...]   # >= 4
#pragma once

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/geo.h"
#include "core/geometry2d.h"
#include "core/types.h"

namespace YAML {
class Node;
}

namespace p2cws::site {

// A crosswalk entrance: the two image points a person clicked along the kerb, in click order.
struct Entrance {
  cv::Point2d p1_px, p2_px;
  cv::Point2d MidpointPx() const { return 0.5 * (p1_px + p2_px); }
};

// The same entrance on the ground, metres (a multi-camera site gives crosswalks in metres).
struct EntranceM {
  cv::Point2d p1_m, p2_m;
};

struct Crosswalk {
  std::string id;
  // >= 1 in a site file; in a camera's view of a multi-camera site the entrances in front of
  // that camera (possibly none: the camera sees the crosswalk but neither kerb).
  std::vector<Entrance> entrances;
  std::vector<EntranceM> entrances_m;  // given (multi-camera), or mapped by the homography
  core::Polygon2d polygon_px;          // may be empty (then no crossing-state / warning area)
  core::Polygon2d polygon_m;           // given, or mapped from polygon_px by the homography
  std::optional<int> signal_group{};   // its pedestrian signal (green = walk), 0..255
};

// A location-semantics region (the paper's segmentation stand-in): pixels inside carry the
// ADE20K class index `ade20k` (road 6, sidewalk 11, person 12, car 20, grass 9, ...).
struct Region {
  std::string label;
  int ade20k = -1;
  core::Polygon2d polygon_px;
};

struct Road {
  std::string id;
  core::Polygon2d polygon_px;
  core::Polygon2d polygon_m;
};

// A driving lane: its centre-line in the driving direction, the lanes a vehicle may continue
// into at its end (`next`, a lane graph checked by core/lane_graph.h), the signal group that
// governs it and its stop line (metres; default: the lane's end).
struct Lane {
  std::string id;
  core::Polyline2d centerline_px;
  core::Polyline2d centerline_m;
  double width_m = 3.5;
  std::vector<std::string> next{};
  std::optional<int> signal_group{};  // 0..255 (SAE J2735 SignalGroupID)
  core::Polyline2d stop_line_m{};     // empty or two points across the lane
};

// Ground-plane calibration: a homography image pixels -> site metres fitted to >= 4 point
// pairs. Site metres are ENU — x east, y north, right-handed with z up — wherever V2X, OBU
// reports or lat/lon enter (reference_position is the origin); FitGroundPlane rejects a mirrored
// frame. Without a reference_position the axes need not point east and north, but they are
// still right-handed.
struct GroundPlane {
  struct Pair {
    cv::Point2d px, m;
  };
  std::vector<Pair> points;
  cv::Matx33d px_to_m = cv::Matx33d::eye();
  cv::Matx33d m_to_px = cv::Matx33d::eye();
  double rms_error_m = 0;  // reprojection error of the pairs, metres
  double max_error_m = 0;
  cv::Point2d ToM(const cv::Point2d& px) const;
  cv::Point2d ToPx(const cv::Point2d& m) const;
};

// Table I: mean heights of the object classes, metres (paper values as defaults).
struct ObjectHeights {
  double person_m = 1.7, cyclist_m = 1.5, car_m = 1.5, bus_m = 2.5, truck_m = 3.0;
  double For(core::ObjectClass c) const;
};

// Table II normalisation factors (paper values as defaults) and the group circle.
struct Normalisers {
  double group = 10;              // N_group / 10 (the reference feeds the raw count)
  double ped_speed_mps = 5;       // s_pedestrian / 5
  double vehicle_dist_m = 10;     // d_vehicle: exp(-d / 10)
  double vehicle_speed_mps = 10;  // s_vehicle / 10
  double crosswalk_dist_m = 10;   // d_cw: exp(-d / 10)
  double group_diameter_m = 5;    // the paper's group boundary: a circle of 5 m diameter
};

struct Site;

// One camera of a multi-camera site (docs/SITE.md, "Several cameras"): its own image, ground
// plane, regions and mask; `view` is the intersection as this camera sees it, a single-camera
// Site whose pixel geometry is the site's metre geometry mapped through the camera's ground
// plane and clipped to what the camera sees, so that every per-camera stage runs unchanged on it.
struct Camera {
  std::string id;                    // [A-Za-z0-9_-]+, unique in the site
  core::Polygon2d mask_px;           // area of the image to ignore (may be empty)
  core::Polygon2d footprint_m;       // the ground the image covers (convex), within
                                     // kMaxCameraRangeM of the calibration points
  std::shared_ptr<const Site> view;  // never null
};

// How far from its calibration points a camera is taken to see (the footprint's bound: near the
// horizon one pixel is metres of ground and nothing is detected there anyway).
constexpr double kMaxCameraRangeM = 150.0;

struct Site {
  std::string path;  // file it came from ("" when built in code)
  std::string name;
  int width_px = 0, height_px = 0;
  std::vector<Crosswalk> crosswalks;
  std::vector<Region> regions;  // later regions are drawn over earlier ones
  std::vector<Road> roads;
  std::vector<Lane> lanes;
  std::optional<GroundPlane> ground;
  std::optional<core::GeoPosition> reference;  // WGS84 position of the metre frame's origin
  int default_ade20k = 11;                     // class of pixels no region covers (sidewalk)
  ObjectHeights heights;
  Normalisers norm;
  cv::Mat label_map;  // CV_16S, width x height: RenderLabelMap(*this), built by ParseSite
  // A multi-camera site: its cameras; the site itself then has no image (width_px,
  // height_px 0, no regions, no ground plane) and its geometry is in metres only. Empty for a
  // single-camera site, which is its own and only view.
  std::vector<Camera> cameras;
  // The file has `cameras:` (maybe empty: a map of the intersection whose cameras are still to
  // be added, as `p2cws site from-mapem` writes it).
  bool multi_camera = false;

  bool HasGround() const { return ground.has_value(); }
  bool MultiCamera() const { return multi_camera; }
  // The camera with this id; nullptr when there is none.
  const Camera* FindCamera(const std::string& id) const;
  // ADE20K class at an image pixel (regions, later over earlier; default_ade20k elsewhere);
  // -1 outside the image. Reads label_map (or renders on the fly when it is empty).
  int SemanticAt(int u_px, int v_px) const;
  // Inside a road polygon or a crosswalk polygon (the PCNC `crossing` state: on the carriageway).
  bool InRoadPx(const cv::Point2d& p_px) const;
};

// The top-level keys of a site file that belong to other stages; ParseSite skips them and
// LoadSite accepts them.
const std::vector<std::string>& OtherSectionKeys();

// Parses the site keys of `root` (a YAML map read from `path`, for messages). Throws core::Error.
Site ParseSite(const YAML::Node& root, const std::string& path);
// Reads and parses a site file; unknown top-level keys (other than OtherSectionKeys()) throw.
Site LoadSite(const std::string& path);

// Throws core::Error naming the site file when a video's frame size differs from
// image_size_px.
void CheckImageSize(const Site& site, int width_px, int height_px, const std::string& video);

// Fits the homography of `points` (>= 4, no three collinear among 4, not all on one line);
// throws core::Error(where + ...) otherwise. Fills the errors.
GroundPlane FitGroundPlane(const std::vector<GroundPlane::Pair>& points, const std::string& where);

// Ground-plane geometry of one camera (metres <-> pixels), used to build a camera's view.
// The part of `polygon_m` that the camera's image covers (Sutherland-Hodgman against the
// image's four edges and the camera's horizon, all straight lines on the ground); empty when the
// camera does not see it. Concave input may give a polygon with degenerate edges, which the
// point-in-polygon tests treat correctly.
core::Polygon2d ClipToImage(const GroundPlane& g, int width_px, int height_px,
                            const core::Polygon2d& polygon_m);
// The ground the image covers, bounded to kMaxCameraRangeM around the calibration points.
core::Polygon2d CameraFootprint(const GroundPlane& g, int width_px, int height_px);
// True when `m` is in front of the camera (on the image side of its horizon).
bool InFrontOfCamera(const GroundPlane& g, const cv::Point2d& m);

// Renders the ADE20K label map (CV_16S, -1 never appears inside) of the site: what `e_loc`
// samples, built once.
cv::Mat RenderLabelMap(const Site& site);

}  // namespace p2cws::site
