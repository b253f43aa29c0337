// A site's lanes, crosswalks and signal groups from an ETSI MAPEM (docs/V2X.md "Sites from a
// MAPEM", docs/SITE.md for the output keys): `p2cws site from-mapem` calls WriteSiteFromMapem.
//
// Geometry (metres, x east, y north, origin at the intersection's refPoint — the site's
// reference_position):
//   * node offsets accumulate (the first from the refPoint); a ComputedLane is its reference
//     lane shifted by offsetX/Y (rotateXY / scale are refused);
//   * vehicle lanes (LaneTypeAttributes vehicle): `centerline_m` in the driving direction — an
//     ingress lane's node list starts at the stop line, so it is reversed; `width_m` is laneWidth
//     plus the first node's dWidth; an ingress lane gets `stop_line_m` across its first node,
//     perpendicular to the lane, one lane width long, right edge first;
//   * every connectsTo of a vehicle lane becomes a connector lane `lane-<from>-<maneuver>-<to>`
//     from the stop line to the connecting lane's first node (a quadratic Bezier tangent to both
//     lanes, or a straight segment when they are parallel), so `next` chains ingress ->
//     connector -> egress. The maneuver is the connection's AllowedManeuvers (straight, left,
//     right, uturn), else the turn angle (> 30 deg left / right);
//   * `signal_group`: a connector's is its connection's signalGroup; an ingress lane's the
//     group all its connections share, else the straight connection's, else the first one's;
//   * crosswalks (LaneTypeAttributes crosswalk): `polygon_m` is the node centre-line widened by
//     half the width to each side (the width as for lanes, 3 m when the MAPEM has none);
//     `signal_group` the first connection's signalGroup (the pedestrian signal).
// Errors are core::Error naming the file: not a MAPEM, truncated, no intersection, a
// connection to a lane not in the laneSet, an unknown intersection id.
#pragma once

#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/geo.h"
#include "v2x/mapem.h"

namespace p2cws::v2x {

struct SiteLaneFromMapem {
  std::string id;
  std::vector<cv::Point2d> centerline_m;
  std::optional<double> width_m;
  std::vector<std::string> next;
  std::optional<int> signal_group;
  std::vector<cv::Point2d> stop_line_m;  // empty or two points
  std::string maneuver;                  // connectors: straight | left | right | uturn
};

struct SiteCrosswalkFromMapem {
  std::string id;
  std::vector<cv::Point2d> polygon_m;
  std::optional<int> signal_group;
};

struct SiteFromMapem {
  std::string name;
  int intersection_id = 0;
  std::optional<int> region;
  int revision = 0;
  core::GeoPosition reference;
  bool has_altitude = false;
  std::vector<SiteLaneFromMapem> lanes;
  std::vector<SiteCrosswalkFromMapem> crosswalks;
  int skipped_lanes = 0;  // lanes of other types (bike lanes, sidewalks, medians, ...)
};

// The MAPEM in `path`: a UPER MAPEM, one GeoNetworking / BTP-B packet (a saved UDP payload), or
// a pcap of Ethernet / GeoNetworking / BTP-B packets (the first packet to port 2003 that
// decodes). Throws core::Error naming the file.
Mapem ReadMapemFile(const std::string& path);

// The site of one intersection (`intersection_id`, default the first). `what` names the source
// in errors.
SiteFromMapem BuildSiteFromMapem(const Mapem& m, const std::string& what,
                                 std::optional<int> intersection_id = std::nullopt);

// The site YAML (docs/SITE.md keys); `image_size` [w, h] is written when given.
std::string SiteYamlFromMapem(const SiteFromMapem& s, const std::string& source,
                              const std::optional<std::pair<int, int>>& image_size);

// ReadMapemFile + BuildSiteFromMapem + SiteYamlFromMapem written to `out_path`.
SiteFromMapem WriteSiteFromMapem(const std::string& mapem_path, const std::string& out_path,
                                 std::optional<int> intersection_id,
                                 const std::optional<std::pair<int, int>>& image_size);

}  // namespace p2cws::v2x
