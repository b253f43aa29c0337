#include "v2x/mapem_site.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

#include "v2x/geonet.h"
#include "v2x/pcap.h"

namespace p2cws::v2x {

namespace {

constexpr double kCrosswalkDefaultWidthM = 3.0;
constexpr double kTurnAngleDeg = 30.0;  // above: a left / right turn when no maneuver bits
constexpr int kBezierSegments = 8;
constexpr double kPi = 3.14159265358979323846;

std::string Describe(const UperError& e) {
  switch (e.failure()) {
    case UperFailure::kTruncated:
      return std::string("truncated MAPEM: ") + e.what();
    case UperFailure::kUnsupported:
      return std::string("MAPEM uses an unsupported form: ") + e.what();
    default:
      return std::string("not a MAPEM: ") + e.what();
  }
}

bool IsPcap(const std::vector<uint8_t>& b) {
  if (b.size() < 4) return false;
  uint32_t magic;
  std::memcpy(&magic, b.data(), 4);
  for (const uint32_t m : {0xa1b2c3d4u, 0xa1b23c4du}) {
    const uint32_t swapped =
        ((m & 0xffu) << 24) | ((m & 0xff00u) << 8) | ((m >> 8) & 0xff00u) | (m >> 24);
    if (magic == m || magic == swapped) return true;
  }
  return false;
}

cv::Point2d Unit(const cv::Point2d& v) {
  const double n = std::hypot(v.x, v.y);
  return n > 0 ? v * (1.0 / n) : cv::Point2d(0, 0);
}

double Cross(const cv::Point2d& a, const cv::Point2d& b) { return a.x * b.y - a.y * b.x; }

struct LaneGeometry {
  const GenericLane* lane = nullptr;
  std::vector<cv::Point2d> nodes;  // absolute, MAPEM order (ingress: from the stop line out)
  std::optional<double> width_m;
  bool ingress = false;
  // In the driving direction.
  std::vector<cv::Point2d> Centerline() const {
    std::vector<cv::Point2d> c = nodes;
    if (ingress) std::reverse(c.begin(), c.end());
    return c;
  }
};

std::string LaneId(int id) { return "lane-" + std::to_string(id); }

std::string ManeuverName(const Connection& c, const cv::Point2d& d_from, const cv::Point2d& d_to) {
  if (c.maneuver) {
    if (*c.maneuver & kManeuverStraight) return "straight";
    if (*c.maneuver & kManeuverLeft) return "left";
    if (*c.maneuver & kManeuverRight) return "right";
    if (*c.maneuver & kManeuverUTurn) return "uturn";
  }
  const double angle = std::atan2(Cross(d_from, d_to), d_from.dot(d_to)) * 180.0 / kPi;
  if (angle > 150.0 || angle < -150.0) return "uturn";
  if (angle > kTurnAngleDeg) return "left";  // x east, y north: counter-clockwise is left
  if (angle < -kTurnAngleDeg) return "right";
  return "straight";
}

// From `a` heading `da` to `b` heading `db`: a quadratic Bezier whose control point is where the
// two tangents meet, or the straight segment when they do not meet ahead of both.
std::vector<cv::Point2d> Connector(const cv::Point2d& a, const cv::Point2d& da,
                                   const cv::Point2d& b, const cv::Point2d& db) {
  const double den = Cross(da, db);
  if (std::abs(den) > 1e-6) {
    const cv::Point2d ab = b - a;
    const double t = Cross(ab, db) / den;  // a + t da = b - s db
    const double s = -Cross(ab, da) / den;
    if (t > 0 && s > 0) {
      const cv::Point2d c = a + da * t;
      std::vector<cv::Point2d> pts;
      for (int i = 0; i <= kBezierSegments; ++i) {
        const double u = static_cast<double>(i) / kBezierSegments;
        pts.push_back(a * ((1 - u) * (1 - u)) + c * (2 * u * (1 - u)) + b * (u * u));
      }
      return pts;
    }
  }
  return {a, b};
}

std::vector<cv::Point2d> Widen(const std::vector<cv::Point2d>& c, double width) {
  std::vector<cv::Point2d> left, right;
  for (size_t i = 0; i < c.size(); ++i) {
    cv::Point2d d(0, 0);
    if (i > 0) d += Unit(c[i] - c[i - 1]);
    if (i + 1 < c.size()) d += Unit(c[i + 1] - c[i]);
    const cv::Point2d n = Unit(cv::Point2d(-d.y, d.x)) * (width / 2);
    left.push_back(c[i] + n);
    right.push_back(c[i] - n);
  }
  std::vector<cv::Point2d> poly = left;
  poly.insert(poly.end(), right.rbegin(), right.rend());
  return poly;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", std::abs(v) < 0.005 ? 0.0 : v);
  std::string s = buf;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s;
}

std::string Points(const std::vector<cv::Point2d>& pts) {
  std::string s = "[";
  for (size_t i = 0; i < pts.size(); ++i) {
    if (i) s += ", ";
    s += "[" + Num(pts[i].x) + ", " + Num(pts[i].y) + "]";
  }
  return s + "]";
}

std::string Quoted(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

}  // namespace

Mapem ReadMapemFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error(path + ": cannot open");
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (bytes.empty()) throw core::Error(path + ": empty file, not a MAPEM");
  if (!IsPcap(bytes) && bytes[0] == 0x11) {
    // A GeoNetworking packet (basic header version 1, next header 1: a saved UDP payload); a
    // UPER MAPEM starts with protocolVersion 2 instead.
    try {
      const GnBtpPacket p = ParseGnBtp(bytes.data(), bytes.size());
      if (p.destination_port != kBtpPortMapem) {
        throw core::Error(path + ": a GeoNetworking packet to BTP port " +
                          std::to_string(p.destination_port) + ", not a MAPEM (2003)");
      }
      return DecodeMapem(p.payload, p.payload_size);
    } catch (const GnError& e) {
      throw core::Error(path + ": not a MAPEM (nor a GeoNetworking packet: " + e.what() + ")");
    } catch (const UperError& e) {
      throw core::Error(path + ": " + Describe(e));
    }
  }
  if (!IsPcap(bytes)) {
    try {
      return DecodeMapem(bytes.data(), bytes.size());
    } catch (const UperError& e) {
      throw core::Error(path + ": " + Describe(e));
    }
  }
  const std::vector<PcapRecord> records = ReadPcap(path);
  size_t to_port = 0;
  std::string last_error;
  for (const PcapRecord& r : records) {
    GnBtpPacket p;
    try {
      p = ParseEthernetGnBtp(r.frame.data(), r.frame.size());
    } catch (const GnError&) {
      continue;
    }
    if (p.destination_port != kBtpPortMapem) continue;
    ++to_port;
    try {
      return DecodeMapem(p.payload, p.payload_size);
    } catch (const UperError& e) {
      last_error = Describe(e);
    }
  }
  if (to_port > 0) {
    throw core::Error(path + ": none of the " + std::to_string(to_port) +
                      " packet(s) to BTP port 2003 decodes; the last: " + last_error);
  }
  throw core::Error(path + ": no MAPEM (GeoNetworking / BTP-B port 2003) among its " +
                    std::to_string(records.size()) + " packet(s)");
}

SiteFromMapem BuildSiteFromMapem(const Mapem& m, const std::string& what,
                                 std::optional<int> intersection_id) {
  if (m.map.intersections.empty()) throw core::Error(what + ": the MAPEM has no intersection");
  const IntersectionGeometry* g = &m.map.intersections.front();
  if (intersection_id) {
    g = nullptr;
    for (const IntersectionGeometry& i : m.map.intersections) {
      if (i.id.id == *intersection_id) g = &i;
    }
    if (!g) {
      throw core::Error(what + ": no intersection " + std::to_string(*intersection_id) +
                        " in the MAPEM");
    }
  }
  const std::string where = what + ": intersection " + std::to_string(g->id.id);
  SiteFromMapem s;
  s.intersection_id = g->id.id;
  s.region = g->id.region;
  s.revision = g->revision;
  s.name = g->name ? *g->name : "MAPEM intersection " + std::to_string(g->id.id);
  s.reference.lat_deg = g->ref_point.latitude * 1e-7;
  s.reference.lon_deg = g->ref_point.longitude * 1e-7;
  if (g->ref_point.elevation_dm) {
    s.has_altitude = true;
    s.reference.alt_m = *g->ref_point.elevation_dm * 0.1;
  }

  // Absolute node positions of every lane (computed lanes after the lanes they copy).
  std::map<int, LaneGeometry> geo;
  for (const GenericLane& l : g->lanes) {
    if (geo.count(l.lane_id)) {
      throw core::Error(where + ": laneID " + std::to_string(l.lane_id) + " appears twice");
    }
    if (!l.computed && l.nodes.size() < 2) {
      throw core::Error(where + " lane " + std::to_string(l.lane_id) + ": fewer than 2 nodes");
    }
    LaneGeometry lg;
    lg.lane = &l;
    lg.ingress = (l.attributes.directional_use & kLaneIngress) &&
                 !(l.attributes.directional_use & kLaneEgress);
    int width_cm = g->lane_width_cm.value_or(0);
    if (!l.computed) {
      cv::Point2d p(0, 0);
      for (const NodeXY& n : l.nodes) {
        p += cv::Point2d(n.x_cm / 100.0, n.y_cm / 100.0);
        lg.nodes.push_back(p);
      }
      if (!l.nodes.empty() && l.nodes.front().d_width_cm) width_cm += *l.nodes.front().d_width_cm;
    }
    if (g->lane_width_cm) lg.width_m = width_cm / 100.0;
    geo[l.lane_id] = lg;
  }
  for (auto& [id, lg] : geo) {
    const GenericLane& l = *lg.lane;
    if (!l.computed) continue;
    const ComputedLane& c = *l.computed;
    const std::string k = where + " lane " + std::to_string(id) + ": computed lane";
    if (c.rotate_xy || c.scale_x || c.scale_y) {
      throw core::Error(k + ": rotateXY / scaleXaxis / scaleYaxis are not supported");
    }
    const auto ref = geo.find(c.reference_lane_id);
    if (ref == geo.end() || ref->second.lane->computed) {
      throw core::Error(k + ": referenceLaneId " + std::to_string(c.reference_lane_id) +
                        " is not a lane with nodes in the laneSet");
    }
    for (const cv::Point2d& p : ref->second.nodes) {
      lg.nodes.push_back(p + cv::Point2d(c.offset_x_cm / 100.0, c.offset_y_cm / 100.0));
    }
  }

  for (const GenericLane& l : g->lanes) {
    const LaneGeometry& lg = geo[l.lane_id];
    const std::string k = where + " lane " + std::to_string(l.lane_id);
    // The end segments give the lane's direction (stop line, connectors): they need a length.
    const size_t n = lg.nodes.size();
    if (lg.nodes[0] == lg.nodes[1] || lg.nodes[n - 2] == lg.nodes[n - 1]) {
      throw core::Error(k + ": two consecutive nodes coincide at an end of the lane");
    }
    if (l.attributes.type == LaneType::kCrosswalk) {
      SiteCrosswalkFromMapem cw;
      cw.id = "crosswalk-" + std::to_string(l.lane_id);
      cw.polygon_m = Widen(lg.nodes, lg.width_m.value_or(kCrosswalkDefaultWidthM));
      for (const Connection& c : l.connects_to) {
        if (c.signal_group && !cw.signal_group) cw.signal_group = c.signal_group;
      }
      s.crosswalks.push_back(cw);
      continue;
    }
    if (l.attributes.type != LaneType::kVehicle) {
      ++s.skipped_lanes;
      continue;
    }
    SiteLaneFromMapem lane;
    lane.id = LaneId(l.lane_id);
    lane.centerline_m = lg.Centerline();
    lane.width_m = lg.width_m;
    const double w = lg.width_m.value_or(3.5);
    const cv::Point2d end = lane.centerline_m.back();
    const cv::Point2d d_end = Unit(end - lane.centerline_m[lane.centerline_m.size() - 2]);
    if (lg.ingress) {
      const cv::Point2d n(-d_end.y, d_end.x);  // left of the driving direction
      lane.stop_line_m = {end - n * (w / 2), end + n * (w / 2)};
    }
    std::vector<SiteLaneFromMapem> connectors;
    std::set<int> groups;
    std::optional<int> straight_group, first_group;
    for (size_t i = 0; i < l.connects_to.size(); ++i) {
      const Connection& c = l.connects_to[i];
      const std::string ck = k + " connectsTo[" + std::to_string(i) + "]";
      if (c.remote_intersection && c.remote_intersection->id != g->id.id) continue;
      const auto to = geo.find(c.lane);
      if (to == geo.end()) {
        throw core::Error(ck + ": lane " + std::to_string(c.lane) + " is not in the laneSet");
      }
      if (to->second.lane->attributes.type != LaneType::kVehicle) {
        throw core::Error(ck + ": lane " + std::to_string(c.lane) + " is not a vehicle lane");
      }
      const std::vector<cv::Point2d> tc = to->second.Centerline();
      const cv::Point2d start = tc.front();
      const cv::Point2d d_start = Unit(tc[1] - tc[0]);
      SiteLaneFromMapem con;
      con.maneuver = ManeuverName(c, d_end, d_start);
      con.id = LaneId(l.lane_id) + "-" + con.maneuver + "-" + std::to_string(c.lane);
      con.centerline_m = Connector(end, d_end, start, d_start);
      con.width_m = lg.width_m;
      con.next = {LaneId(c.lane)};
      con.signal_group = c.signal_group;
      if (c.signal_group) {
        groups.insert(*c.signal_group);
        if (!first_group) first_group = c.signal_group;
        if (con.maneuver == "straight" && !straight_group) straight_group = c.signal_group;
      }
      lane.next.push_back(con.id);
      connectors.push_back(con);
    }
    if (groups.size() == 1) {
      lane.signal_group = *groups.begin();
    } else if (straight_group) {
      lane.signal_group = straight_group;
    } else {
      lane.signal_group = first_group;
    }
    s.lanes.push_back(lane);
    s.lanes.insert(s.lanes.end(), connectors.begin(), connectors.end());
  }
  return s;
}

std::string SiteYamlFromMapem(const SiteFromMapem& s, const std::string& source,
                              const std::optional<std::pair<int, int>>& image_size) {
  std::ostringstream y;
  y << "# Site built by `p2cws site from-mapem` from " << source << ": MAPEM intersection "
    << s.intersection_id;
  if (s.region) y << " (region " << *s.region << ")";
  y << ", revision " << s.revision << ".\n";
  y << "# Metres: x east, y north of the intersection's refPoint (reference_position).\n";
  y << "# A map of the intersection: add each camera under `cameras:` (id, image_size_px and a\n";
  y << "# ground_plane; docs/SITE.md, \"Several cameras\"), then `p2cws site check` it.\n";
  y << "name: " << Quoted(s.name) << "\n";
  char ref[160];
  std::snprintf(ref, sizeof ref, "reference_position: {lat_deg: %.7f, lon_deg: %.7f",
                s.reference.lat_deg, s.reference.lon_deg);
  y << ref;
  if (s.has_altitude) y << ", alt_m: " << Num(s.reference.alt_m);
  y << "}\n";
  if (!s.lanes.empty()) {
    y << "lanes:\n";
    for (const SiteLaneFromMapem& l : s.lanes) {
      y << "  - id: " << l.id << "\n";
      y << "    centerline_m: " << Points(l.centerline_m) << "\n";
      if (l.width_m) y << "    width_m: " << Num(*l.width_m) << "\n";
      if (!l.next.empty()) {
        y << "    next: [";
        for (size_t i = 0; i < l.next.size(); ++i) y << (i ? ", " : "") << l.next[i];
        y << "]\n";
      }
      if (l.signal_group) y << "    signal_group: " << *l.signal_group << "\n";
      if (!l.stop_line_m.empty()) y << "    stop_line_m: " << Points(l.stop_line_m) << "\n";
    }
  }
  if (!s.crosswalks.empty()) {
    y << "crosswalks:\n";
    for (const SiteCrosswalkFromMapem& c : s.crosswalks) {
      y << "  - id: " << c.id << "\n";
      y << "    polygon_m: " << Points(c.polygon_m) << "\n";
      // The kerb ends of the widened crosswalk (left[0], right[0]) and (left[n-1], right[n-1]):
      // the polygon is the left side, then the right side reversed.
      const size_t n = c.polygon_m.size() / 2;
      if (n >= 2 && c.polygon_m.size() == 2 * n) {
        y << "    entrance_m: [" << Points({c.polygon_m[0], c.polygon_m[2 * n - 1]}) << ", "
          << Points({c.polygon_m[n - 1], c.polygon_m[n]}) << "]\n";
      }
      if (c.signal_group) y << "    signal_group: " << *c.signal_group << "\n";
    }
  }
  if (image_size) {
    y << "# A camera of " << image_size->first << "x" << image_size->second
      << " px, to calibrate (>= 4 ground points):\n";
    y << "# cameras:\n#   - id: cam1\n#     image_size_px: [" << image_size->first << ", "
      << image_size->second << "]\n";
    y << "#     ground_plane: {points: [{px: [u, v], m: [x, y]}, ...]}\n";
  }
  y << "cameras: []\n";
  return y.str();
}

SiteFromMapem WriteSiteFromMapem(const std::string& mapem_path, const std::string& out_path,
                                 std::optional<int> intersection_id,
                                 const std::optional<std::pair<int, int>>& image_size) {
  const Mapem m = ReadMapemFile(mapem_path);
  SiteFromMapem s = BuildSiteFromMapem(m, mapem_path, intersection_id);
  const std::string yaml = SiteYamlFromMapem(s, mapem_path, image_size);
  std::ofstream out(out_path);
  if (!out) throw core::Error(out_path + ": cannot create");
  out << yaml;
  if (!out) throw core::Error(out_path + ": write failed");
  return s;
}

}  // namespace p2cws::v2x
