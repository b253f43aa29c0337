#include "site/site.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/error.h"
#include "core/lane_graph.h"
#include "core/yaml_file.h"

namespace p2cws::site {

namespace {

// "file:line: key" for messages; yaml-cpp marks are 0-based.
std::string At(const std::string& path, const YAML::Node& node, const std::string& key) {
  const int line = node.Mark().line;
  return path + (line >= 0 ? ":" + std::to_string(line + 1) : std::string()) + ": " + key;
}

[[noreturn]] void Fail(const std::string& path, const YAML::Node& node, const std::string& key,
                       const std::string& what) {
  throw core::Error(At(path, node, key) + ": " + what);
}

double Number(const std::string& path, const YAML::Node& n, const std::string& key) {
  double v = 0;
  try {
    if (!n.IsScalar()) Fail(path, n, key, "expected a number");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(path, n, key, "expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) Fail(path, n, key, "must be finite");
  return v;
}

double Positive(const std::string& path, const YAML::Node& n, const std::string& key) {
  const double v = Number(path, n, key);
  if (!(v > 0)) Fail(path, n, key, "must be > 0");
  return v;
}

int Integer(const std::string& path, const YAML::Node& n, const std::string& key) {
  const double v = Number(path, n, key);
  if (v != std::floor(v) || std::abs(v) > 1e9) Fail(path, n, key, "expected an integer");
  return static_cast<int>(v);
}

std::string Text(const std::string& path, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar() || n.Scalar().empty()) Fail(path, n, key, "expected a non-empty string");
  return n.Scalar();
}

cv::Point2d Point(const std::string& path, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 2) Fail(path, n, key, "expected a point [x, y]");
  return {Number(path, n[0], key + "[0]"), Number(path, n[1], key + "[1]")};
}

std::vector<cv::Point2d> Points(const std::string& path, const YAML::Node& n,
                                const std::string& key, size_t min_points) {
  if (!n.IsSequence()) Fail(path, n, key, "expected a list of points [[x, y], ...]");
  std::vector<cv::Point2d> pts;
  for (size_t i = 0; i < n.size(); ++i)
    pts.push_back(Point(path, n[i], key + "[" + std::to_string(i) + "]"));
  if (pts.size() < min_points)
    Fail(path, n, key,
         "needs at least " + std::to_string(min_points) + " points, has " +
             std::to_string(pts.size()));
  return pts;
}

void CheckInImage(const Site& s, const std::string& path, const YAML::Node& n,
                  const std::string& key, const std::vector<cv::Point2d>& pts) {
  // Points may lie on the border (a polygon running off-screen is clicked at the edge).
  for (size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].x < 0 || pts[i].y < 0 || pts[i].x > s.width_px || pts[i].y > s.height_px) {
      Fail(path, n, key + "[" + std::to_string(i) + "]",
           "point (" + std::to_string(pts[i].x) + ", " + std::to_string(pts[i].y) +
               ") is outside the image (image_size_px " + std::to_string(s.width_px) + "x" +
               std::to_string(s.height_px) + ")");
    }
  }
}

core::Polygon2d PolygonKey(const Site& s, const std::string& path, const YAML::Node& n,
                           const std::string& key, bool pixels) {
  core::Polygon2d poly = Points(path, n, key, 3);
  if (pixels) CheckInImage(s, path, n, key, poly);
  const std::string problem = core::PolygonProblem(poly);
  if (!problem.empty()) Fail(path, n, key, problem);
  return poly;
}

void CheckKeys(const std::string& path, const YAML::Node& map, const std::string& where,
               const std::set<std::string>& known) {
  if (!map.IsMap()) Fail(path, map, where, "expected a map");
  for (const auto& kv : map) {
    const std::string k = core::KeyText(kv.first, where.empty() ? path : path + ": " + where);
    if (!known.count(k)) {
      std::string list;
      for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
      Fail(path, kv.first, where.empty() ? k : where + "." + k,
           "unknown key (known: " + list + ")");
    }
  }
}

const YAML::Node Required(const std::string& path, const YAML::Node& map, const std::string& where,
                          const std::string& key) {
  const YAML::Node n = map[key];
  if (!n) Fail(path, map, where, "missing key '" + key + "'");
  return n;
}

template <typename F>
void ForEachItem(const std::string& path, const YAML::Node& list, const std::string& key, F f) {
  if (!list.IsSequence()) Fail(path, list, key, "expected a list");
  for (size_t i = 0; i < list.size(); ++i) f(list[i], key + "[" + std::to_string(i) + "]");
}

void ParseEntrances(const Site& s, const std::string& path, const YAML::Node& n,
                    const std::string& key, Crosswalk* cw) {
  // One entrance [[u1, v1], [u2, v2]], or a list of them [[[u1, v1], [u2, v2]], ...].
  if (!n.IsSequence() || n.size() == 0) Fail(path, n, key, "expected [[u1, v1], [u2, v2]]");
  const bool many = n[0].IsSequence() && n[0].size() > 0 && n[0][0].IsSequence();
  auto one = [&](const YAML::Node& e, const std::string& k) {
    const std::vector<cv::Point2d> pts = Points(path, e, k, 2);
    if (pts.size() != 2) Fail(path, e, k, "an entrance is exactly two points [[u1, v1], [u2, v2]]");
    CheckInImage(s, path, e, k, pts);
    if (pts[0] == pts[1]) Fail(path, e, k, "the two entrance points are the same");
    cw->entrances.push_back({pts[0], pts[1]});
  };
  if (many) {
    for (size_t i = 0; i < n.size(); ++i) one(n[i], key + "[" + std::to_string(i) + "]");
  } else {
    one(n, key);
  }
}

// One entrance [[x1, y1], [x2, y2]] or a list of them, metres (ParseEntrances' shape).
void ParseEntrancesM(const std::string& path, const YAML::Node& n, const std::string& key,
                     Crosswalk* cw) {
  if (!n.IsSequence() || n.size() == 0) Fail(path, n, key, "expected [[x1, y1], [x2, y2]]");
  const bool many = n[0].IsSequence() && n[0].size() > 0 && n[0][0].IsSequence();
  auto one = [&](const YAML::Node& e, const std::string& k) {
    const std::vector<cv::Point2d> pts = Points(path, e, k, 2);
    if (pts.size() != 2) Fail(path, e, k, "an entrance is exactly two points [[x1, y1], [x2, y2]]");
    if (pts[0] == pts[1]) Fail(path, e, k, "the two entrance points are the same");
    cw->entrances_m.push_back({pts[0], pts[1]});
  };
  if (many) {
    for (size_t i = 0; i < n.size(); ++i) one(n[i], key + "[" + std::to_string(i) + "]");
  } else {
    one(n, key);
  }
}

core::Polygon2d MapPolygon(const GroundPlane& g, const core::Polygon2d& px) {
  core::Polygon2d m;
  for (const auto& p : px) m.push_back(g.ToM(p));
  return m;
}

}  // namespace

cv::Point2d GroundPlane::ToM(const cv::Point2d& px) const {
  const cv::Vec3d h = px_to_m * cv::Vec3d(px.x, px.y, 1.0);
  return {h[0] / h[2], h[1] / h[2]};
}

cv::Point2d GroundPlane::ToPx(const cv::Point2d& m) const {
  const cv::Vec3d h = m_to_px * cv::Vec3d(m.x, m.y, 1.0);
  return {h[0] / h[2], h[1] / h[2]};
}

double ObjectHeights::For(core::ObjectClass c) const {
  switch (c) {
    case core::ObjectClass::kPerson:
      return person_m;
    case core::ObjectClass::kCyclist:
      return cyclist_m;
    case core::ObjectClass::kCar:
      return car_m;
    case core::ObjectClass::kBus:
      return bus_m;
    case core::ObjectClass::kTruck:
      return truck_m;
  }
  return person_m;
}

int Site::SemanticAt(int u, int v) const {
  if (u < 0 || v < 0 || u >= width_px || v >= height_px) return -1;
  if (!label_map.empty()) return label_map.at<int16_t>(v, u);
  int label = default_ade20k;
  for (const auto& r : regions)
    if (core::PointInPolygon(r.polygon_px, {u + 0.5, v + 0.5})) label = r.ade20k;
  return label;
}

bool Site::InRoadPx(const cv::Point2d& p) const {
  for (const auto& r : roads)
    if (core::PointInPolygon(r.polygon_px, p)) return true;
  for (const auto& c : crosswalks)
    if (!c.polygon_px.empty() && core::PointInPolygon(c.polygon_px, p)) return true;
  return false;
}

const std::vector<std::string>& OtherSectionKeys() {
  static const std::vector<std::string> keys = {"detector", "pose",     "schedule",
                                                "tracker",  "tracking", "features",
                                                "intent",   "warnings", "description"};
  return keys;
}

GroundPlane FitGroundPlane(const std::vector<GroundPlane::Pair>& points, const std::string& where) {
  if (points.size() < 4)
    throw core::Error(where + ": a homography needs at least 4 point pairs, has " +
                      std::to_string(points.size()));
  std::vector<cv::Point2d> px, m;
  for (const auto& p : points) {
    px.push_back(p.px);
    m.push_back(p.m);
  }
  // Degenerate layouts: all points on one line (in either frame), or — with exactly 4 — three
  // of them on one line; the homography is then not determined.
  auto collinear3 = [](const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
    const double area2 = std::abs(core::Cross(b - a, c - a));
    const double scale = std::max({core::Norm(b - a), core::Norm(c - a), core::Norm(c - b)});
    return area2 <= 1e-3 * scale * scale;  // < ~0.06 degrees of spread
  };
  for (const auto* set : {&px, &m}) {
    const char* frame = set == &px ? "px" : "m";
    const size_t n = set->size();
    bool all_on_line = true;
    for (size_t i = 2; i < n && all_on_line; ++i)
      for (size_t j = 1; j < i && all_on_line; ++j)
        all_on_line = collinear3((*set)[0], (*set)[j], (*set)[i]);
    if (all_on_line)
      throw core::Error(where + ": the " + std::string(frame) +
                        " points are collinear (all on one line): a homography needs points "
                        "spread over the ground plane");
    if (n == 4) {
      for (size_t a = 0; a < 4; ++a) {
        std::vector<cv::Point2d> three;
        for (size_t k = 0; k < 4; ++k)
          if (k != a) three.push_back((*set)[k]);
        if (collinear3(three[0], three[1], three[2]))
          throw core::Error(where + ": with 4 pairs no three may be collinear, but the " +
                            std::string(frame) + " points other than points[" + std::to_string(a) +
                            "] are on one line");
      }
    }
  }
  const cv::Mat h = cv::findHomography(px, m, 0);
  if (h.empty()) throw core::Error(where + ": the homography could not be fitted");
  GroundPlane g;
  g.points = points;
  g.px_to_m = cv::Matx33d(h);
  g.m_to_px = g.px_to_m.inv();
  double sum2 = 0;
  for (const auto& p : points) {
    const double e = core::Norm(g.ToM(p.px) - p.m);
    sum2 += e * e;
    g.max_error_m = std::max(g.max_error_m, e);
  }
  g.rms_error_m = std::sqrt(sum2 / static_cast<double>(points.size()));
  // The horizon must not pass through the calibrated area: every point in front of the camera.
  for (const auto& p : points) {
    const cv::Vec3d v = g.px_to_m * cv::Vec3d(p.px.x, p.px.y, 1.0);
    const cv::Vec3d v0 = g.px_to_m * cv::Vec3d(points[0].px.x, points[0].px.y, 1.0);
    if (v[2] * v0[2] <= 0)
      throw core::Error(where +
                        ": the fitted homography puts the horizon between the points "
                        "(check the pairing of px and m)");
  }
  // The metre frame must be right-handed with z up (ENU: x east, y north): a camera above the
  // ground sees it mirrored in the image (u right, v down), so the homography's Jacobian has a
  // negative determinant at every calibration point. A positive one is a mirrored frame (y south,
  // or x and y swapped): headings, lane directions and lat/lon would all come out wrong.
  for (size_t i = 0; i < points.size(); ++i) {
    const cv::Point2d o = g.ToM(points[i].px);
    const cv::Point2d du = g.ToM(points[i].px + cv::Point2d(1, 0)) - o;
    const cv::Point2d dv = g.ToM(points[i].px + cv::Point2d(0, 1)) - o;
    if (core::Cross(du, dv) >= 0)
      throw core::Error(where + ": the metre frame is mirrored at points[" + std::to_string(i) +
                        "] (seen from the camera, x to y turns clockwise): site metres are ENU "
                        "(x east, y north, right-handed; docs/SITE.md) — check the signs of m");
  }
  return g;
}

cv::Mat RenderLabelMap(const Site& site) {
  cv::Mat map(site.height_px, site.width_px, CV_16S, cv::Scalar(site.default_ade20k));
  for (const auto& r : site.regions) {
    // Pixel (u, v) is labelled when its centre (u + 0.5, v + 0.5) is inside, as SemanticAt's
    // fallback does; fillPoly with a half-pixel shift gives the same coverage up to boundary
    // pixels, so do the exact test inside the polygon's bounding box.
    double x0 = site.width_px, y0 = site.height_px, x1 = 0, y1 = 0;
    for (const auto& p : r.polygon_px) {
      x0 = std::min(x0, p.x);
      y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x);
      y1 = std::max(y1, p.y);
    }
    const int u0 = std::max(0, static_cast<int>(std::floor(x0)) - 1);
    const int v0 = std::max(0, static_cast<int>(std::floor(y0)) - 1);
    const int u1 = std::min(site.width_px - 1, static_cast<int>(std::ceil(x1)) + 1);
    const int v1 = std::min(site.height_px - 1, static_cast<int>(std::ceil(y1)) + 1);
    for (int v = v0; v <= v1; ++v) {
      int16_t* row = map.ptr<int16_t>(v);
      for (int u = u0; u <= u1; ++u)
        if (core::PointInPolygon(r.polygon_px, {u + 0.5, v + 0.5}))
          row[u] = static_cast<int16_t>(r.ade20k);
    }
  }
  return map;
}

namespace {

// The sections of a site file (docs/SITE.md), in the order ParseSite reads them.

// `where`: the map's key path ("" at the top, "cameras[1]" in a camera), for messages.
void ParseImageSize(const std::string& path, const YAML::Node& map, const std::string& where,
                    Site* s) {
  const std::string k = where.empty() ? "image_size_px" : where + ".image_size_px";
  const YAML::Node size = Required(path, map, where, "image_size_px");
  if (!size.IsSequence() || size.size() != 2) Fail(path, size, k, "expected [width, height]");
  s->width_px = Integer(path, size[0], k + "[0]");
  s->height_px = Integer(path, size[1], k + "[1]");
  if (s->width_px < 16 || s->height_px < 16 || s->width_px > 16384 || s->height_px > 16384)
    Fail(path, size, k, "width and height must be in [16, 16384]");
}

core::GeoPosition ParseReferencePosition(const std::string& path, const YAML::Node& n) {
  CheckKeys(path, n, "reference_position", {"lat_deg", "lon_deg", "alt_m"});
  core::GeoPosition g;
  g.lat_deg = Number(path, Required(path, n, "reference_position", "lat_deg"),
                     "reference_position.lat_deg");
  g.lon_deg = Number(path, Required(path, n, "reference_position", "lon_deg"),
                     "reference_position.lon_deg");
  if (n["alt_m"]) g.alt_m = Number(path, n["alt_m"], "reference_position.alt_m");
  if (!core::ValidGeoPosition(g))
    Fail(path, n, "reference_position", "latitude must be in [-90, 90], longitude in [-180, 180]");
  return g;
}

void ParseObjectHeights(const std::string& path, const YAML::Node& n, ObjectHeights* heights) {
  CheckKeys(path, n, "object_heights_m", {"person", "cyclist", "car", "bus", "truck"});
  auto h = [&](const char* k, double* v) {
    if (n[k]) *v = Positive(path, n[k], std::string("object_heights_m.") + k);
  };
  h("person", &heights->person_m);
  h("cyclist", &heights->cyclist_m);
  h("car", &heights->car_m);
  h("bus", &heights->bus_m);
  h("truck", &heights->truck_m);
}

void ParseNormalisers(const std::string& path, const YAML::Node& n, Normalisers* norm) {
  CheckKeys(path, n, "normalisers",
            {"group", "ped_speed_mps", "vehicle_dist_m", "vehicle_speed_mps", "crosswalk_dist_m",
             "group_diameter_m"});
  auto f = [&](const char* k, double* v) {
    if (n[k]) *v = Positive(path, n[k], std::string("normalisers.") + k);
  };
  f("group", &norm->group);
  f("ped_speed_mps", &norm->ped_speed_mps);
  f("vehicle_dist_m", &norm->vehicle_dist_m);
  f("vehicle_speed_mps", &norm->vehicle_speed_mps);
  f("crosswalk_dist_m", &norm->crosswalk_dist_m);
  f("group_diameter_m", &norm->group_diameter_m);
}

// `s`: the image size (the pixel points must lie inside); `key`: "ground_plane" or
// "cameras[i].ground_plane".
GroundPlane ParseGroundPlane(const Site& s, const std::string& path, const YAML::Node& n,
                             const std::string& key) {
  CheckKeys(path, n, key, {"points"});
  const YAML::Node pts = Required(path, n, key, "points");
  std::vector<GroundPlane::Pair> pairs;
  ForEachItem(path, pts, key + ".points", [&](const YAML::Node& p, const std::string& k) {
    CheckKeys(path, p, k, {"px", "m"});
    GroundPlane::Pair pair;
    pair.px = Point(path, Required(path, p, k, "px"), k + ".px");
    pair.m = Point(path, Required(path, p, k, "m"), k + ".m");
    CheckInImage(s, path, p, k + ".px", {pair.px});
    pairs.push_back(pair);
  });
  return FitGroundPlane(pairs, At(path, pts, key + ".points"));
}

// Crosswalk, road and lane ids share one set.
void UniqueId(const std::string& path, const YAML::Node& n, const std::string& k,
              const std::string& id, std::set<std::string>* ids) {
  if (!ids->insert(id).second) Fail(path, n, k, "id '" + id + "' is used twice");
}

// A signal group id: an integer in 0..255 (SAE J2735 SignalGroupID).
int SignalGroup(const std::string& path, const YAML::Node& n, const std::string& key) {
  const int g = Integer(path, n, key);
  if (g < 0 || g > 255) Fail(path, n, key, "must be in 0..255 (SignalGroupID)");
  return g;
}

// The parsers of one list item below: `s` has the image size and ground plane already.

// A site without an image (width_px 0: a multi-camera site) has its crosswalks in metres only:
// `polygon_m` and `entrance_m` instead of `entrance_px` / `polygon_px`.
Crosswalk ParseCrosswalk(const Site& s, const std::string& path, const YAML::Node& n,
                         const std::string& k, std::set<std::string>* ids) {
  const bool metres_only = s.width_px == 0;
  if (metres_only)
    CheckKeys(path, n, k, {"id", "entrance_m", "polygon_m", "signal_group"});
  else
    CheckKeys(path, n, k, {"id", "entrance_px", "polygon_px", "polygon_m", "signal_group"});
  Crosswalk cw;
  if (n["signal_group"])
    cw.signal_group = SignalGroup(path, n["signal_group"], k + ".signal_group");
  cw.id = Text(path, Required(path, n, k, "id"), k + ".id");
  UniqueId(path, n["id"], k + ".id", cw.id, ids);
  if (metres_only) {
    ParseEntrancesM(path, Required(path, n, k, "entrance_m"), k + ".entrance_m", &cw);
    cw.polygon_m = PolygonKey(s, path, Required(path, n, k, "polygon_m"), k + ".polygon_m", false);
    return cw;
  }
  ParseEntrances(s, path, Required(path, n, k, "entrance_px"), k + ".entrance_px", &cw);
  if (s.ground)
    for (const auto& e : cw.entrances)
      cw.entrances_m.push_back({s.ground->ToM(e.p1_px), s.ground->ToM(e.p2_px)});
  if (n["polygon_px"])
    cw.polygon_px = PolygonKey(s, path, n["polygon_px"], k + ".polygon_px", true);
  if (n["polygon_m"]) {
    cw.polygon_m = PolygonKey(s, path, n["polygon_m"], k + ".polygon_m", false);
  } else if (s.ground && !cw.polygon_px.empty()) {
    cw.polygon_m = MapPolygon(*s.ground, cw.polygon_px);
  }
  return cw;
}

Region ParseRegion(const Site& s, const std::string& path, const YAML::Node& n,
                   const std::string& k) {
  CheckKeys(path, n, k, {"label", "ade20k", "polygon_px"});
  Region r;
  r.label = Text(path, Required(path, n, k, "label"), k + ".label");
  r.ade20k = Integer(path, Required(path, n, k, "ade20k"), k + ".ade20k");
  if (r.ade20k < 0 || r.ade20k > 149)
    Fail(path, n["ade20k"], k + ".ade20k", "ADE20K class indices are 0..149");
  r.polygon_px = PolygonKey(s, path, Required(path, n, k, "polygon_px"), k + ".polygon_px", true);
  return r;
}

Road ParseRoad(const Site& s, const std::string& path, const YAML::Node& n, const std::string& k,
               std::set<std::string>* ids) {
  if (s.width_px == 0)
    CheckKeys(path, n, k, {"id", "polygon_m"});
  else
    CheckKeys(path, n, k, {"id", "polygon_px", "polygon_m"});
  Road r;
  r.id = Text(path, Required(path, n, k, "id"), k + ".id");
  UniqueId(path, n["id"], k + ".id", r.id, ids);
  if (!n["polygon_px"] && !n["polygon_m"]) Fail(path, n, k, "needs polygon_px or polygon_m");
  if (n["polygon_px"]) r.polygon_px = PolygonKey(s, path, n["polygon_px"], k + ".polygon_px", true);
  if (n["polygon_m"])
    r.polygon_m = PolygonKey(s, path, n["polygon_m"], k + ".polygon_m", false);
  else if (s.ground)
    r.polygon_m = MapPolygon(*s.ground, r.polygon_px);
  if (r.polygon_px.empty() && s.ground) {
    for (const auto& m : r.polygon_m) r.polygon_px.push_back(s.ground->ToPx(m));
  }
  return r;
}

Lane ParseLane(const Site& s, const std::string& path, const YAML::Node& n, const std::string& k,
               std::set<std::string>* ids) {
  if (s.width_px == 0)
    CheckKeys(path, n, k, {"id", "centerline_m", "width_m", "next", "signal_group", "stop_line_m"});
  else
    CheckKeys(
        path, n, k,
        {"id", "centerline_px", "centerline_m", "width_m", "next", "signal_group", "stop_line_m"});
  Lane l;
  l.id = Text(path, Required(path, n, k, "id"), k + ".id");
  UniqueId(path, n["id"], k + ".id", l.id, ids);
  if (!n["centerline_px"] && !n["centerline_m"])
    Fail(path, n, k, "needs centerline_px or centerline_m");
  if (n["centerline_px"]) {
    l.centerline_px = Points(path, n["centerline_px"], k + ".centerline_px", 2);
    CheckInImage(s, path, n["centerline_px"], k + ".centerline_px", l.centerline_px);
  }
  if (n["centerline_m"]) {
    l.centerline_m = Points(path, n["centerline_m"], k + ".centerline_m", 2);
  } else if (s.ground) {
    for (const auto& p : l.centerline_px) l.centerline_m.push_back(s.ground->ToM(p));
  }
  if (l.centerline_px.empty() && s.ground)
    for (const auto& m : l.centerline_m) l.centerline_px.push_back(s.ground->ToPx(m));
  if (n["width_m"]) l.width_m = Positive(path, n["width_m"], k + ".width_m");
  if (const YAML::Node next = n["next"]) {
    if (!next.IsSequence()) Fail(path, next, k + ".next", "expected a list of lane ids");
    for (size_t i = 0; i < next.size(); ++i)
      l.next.push_back(Text(path, next[i], k + ".next[" + std::to_string(i) + "]"));
  }
  if (n["signal_group"]) l.signal_group = SignalGroup(path, n["signal_group"], k + ".signal_group");
  if (const YAML::Node sl = n["stop_line_m"]) {
    l.stop_line_m = Points(path, sl, k + ".stop_line_m", 2);
    if (l.stop_line_m.size() != 2)
      Fail(path, sl, k + ".stop_line_m", "expected two points [[x, y], [x, y]]");
    if (core::Norm(l.stop_line_m[1] - l.stop_line_m[0]) < 0.1)
      Fail(path, sl, k + ".stop_line_m", "the two points are less than 0.1 m apart");
  }
  return l;
}

}  // namespace

namespace {

// The half-planes of the ground (a x + b y + c >= 0, metres) whose intersection is what the image
// covers. A pixel is (u, v, 1) ~ M (x, y, 1) with M = m_to_px, rows r0, r1, r2, and
// w = r2 . (x, y, 1) has one sign in front of the camera (that of the calibration points), so
// u >= 0, u <= W, v >= 0, v <= H and "in front" are each linear in (x, y). The last one keeps w
// above a millionth of its value at the calibration points: ground a million times farther than
// those is no longer "in front" in any useful sense.
std::array<cv::Vec3d, 5> ImageHalfPlanes(const GroundPlane& g, int width_px, int height_px) {
  const cv::Matx33d& M = g.m_to_px;
  const cv::Vec3d r0(M(0, 0), M(0, 1), M(0, 2)), r1(M(1, 0), M(1, 1), M(1, 2)),
      r2(M(2, 0), M(2, 1), M(2, 2));
  const cv::Point2d m0 = g.points.empty() ? cv::Point2d() : g.points.front().m;
  const double w0 = r2[0] * m0.x + r2[1] * m0.y + r2[2];
  const double sign = w0 >= 0 ? 1.0 : -1.0;
  const double w = width_px, h = height_px;
  return {sign * r0, sign * (w * r2 - r0), sign * r1, sign * (h * r2 - r1),
          sign * r2 - cv::Vec3d(0, 0, 1e-6 * std::abs(w0))};
}

core::Polygon2d ClipAll(core::Polygon2d poly, const std::array<cv::Vec3d, 5>& planes) {
  for (const auto& h : planes) poly = core::ClipPolygonHalfPlane(poly, h);
  // A polygon that only touches the image (an edge along its border) is not seen.
  if (std::abs(core::SignedArea(poly)) < 1e-9) poly.clear();
  return poly;
}

double Side(const cv::Vec3d& h, const cv::Point2d& p) { return h[0] * p.x + h[1] * p.y + h[2]; }

// Pixel points of a metre polygon the camera sees in full (clipped already), kept on the image.
core::Polygon2d ToPixels(const GroundPlane& g, int width_px, int height_px,
                         const core::Polygon2d& m) {
  core::Polygon2d px;
  for (const auto& p : m) {
    const cv::Point2d q = g.ToPx(p);
    // The clip puts vertices on the image border up to rounding; keep them on it.
    px.emplace_back(std::clamp(q.x, 0.0, static_cast<double>(width_px)),
                    std::clamp(q.y, 0.0, static_cast<double>(height_px)));
  }
  return px;
}

// The first piece of a metre polyline in front of the camera, in pixels (may leave the image:
// only drawn).
core::Polyline2d PolylineToPixels(const GroundPlane& g, const cv::Vec3d& front,
                                  const core::Polyline2d& m) {
  core::Polyline2d px;
  for (size_t i = 0; i < m.size(); ++i) {
    const double si = Side(front, m[i]);
    if (si >= 0) px.push_back(g.ToPx(m[i]));
    if (i + 1 == m.size()) break;
    const double sj = Side(front, m[i + 1]);
    if ((si >= 0) == (sj >= 0)) continue;
    px.push_back(g.ToPx(m[i] + si / (si - sj) * (m[i + 1] - m[i])));  // where it crosses
    if (si >= 0) break;  // leaving the camera's half-plane: the first piece ends
  }
  if (px.size() < 2) px.clear();
  return px;
}

bool ValidCameraId(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (const char c : id)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') return false;
  return true;
}

// One item of `cameras:`; `site`: the metre geometry, parsed already.
Camera ParseCamera(const Site& site, const std::string& path, const YAML::Node& n,
                   const std::string& k, std::set<std::string>* camera_ids) {
  CheckKeys(path, n, k,
            {"id", "image_size_px", "ground_plane", "regions", "mask_px", "default_ade20k",
             "entrance_px"});
  Camera cam;
  cam.id = Text(path, Required(path, n, k, "id"), k + ".id");
  if (!ValidCameraId(cam.id))
    Fail(path, n["id"], k + ".id", "'" + cam.id + "': a camera id is [A-Za-z0-9_-]+ (1-64)");
  if (!camera_ids->insert(cam.id).second)
    Fail(path, n["id"], k + ".id", "camera id '" + cam.id + "' is used twice");
  auto v = std::make_shared<Site>();
  v->path = site.path;
  v->name = site.name.empty() ? cam.id : site.name + "/" + cam.id;
  v->reference = site.reference;
  v->heights = site.heights;
  v->norm = site.norm;
  v->default_ade20k = site.default_ade20k;
  ParseImageSize(path, n, k, v.get());
  if (const YAML::Node d = n["default_ade20k"]) {
    v->default_ade20k = Integer(path, d, k + ".default_ade20k");
    if (v->default_ade20k < 0 || v->default_ade20k > 149)
      Fail(path, d, k + ".default_ade20k", "ADE20K class indices are 0..149");
  }
  v->ground = ParseGroundPlane(*v, path, Required(path, n, k, "ground_plane"), k + ".ground_plane");
  const GroundPlane& g = *v->ground;
  const auto planes = ImageHalfPlanes(g, v->width_px, v->height_px);
  if (const YAML::Node list = n["regions"]) {
    ForEachItem(path, list, k + ".regions", [&](const YAML::Node& r, const std::string& rk) {
      v->regions.push_back(ParseRegion(*v, path, r, rk));
    });
  }
  if (const YAML::Node m = n["mask_px"])
    cam.mask_px = PolygonKey(*v, path, m, k + ".mask_px", true);
  // Per-camera entrances in this camera's pixels: {crosswalk id: entrance(s)}.
  std::map<std::string, std::vector<Entrance>> given;
  if (const YAML::Node e = n["entrance_px"]) {
    if (!e.IsMap())
      Fail(path, e, k + ".entrance_px", "expected {crosswalk id: [[u1, v1], [u2, v2]]}");
    for (const auto& kv : e) {
      const std::string id = core::KeyText(kv.first, path + ": " + k + ".entrance_px");
      const std::string ek = k + ".entrance_px." + id;
      const bool known = std::any_of(site.crosswalks.begin(), site.crosswalks.end(),
                                     [&](const Crosswalk& c) { return c.id == id; });
      if (!known) Fail(path, kv.first, ek, "no crosswalk '" + id + "' in the site");
      Crosswalk tmp;
      ParseEntrances(*v, path, kv.second, ek, &tmp);
      given[id] = tmp.entrances;
    }
  }
  // The site's metre geometry as this camera sees it.
  for (const Crosswalk& c : site.crosswalks) {
    Crosswalk vc;
    vc.id = c.id;
    vc.polygon_m = c.polygon_m;
    vc.entrances_m = c.entrances_m;
    vc.signal_group = c.signal_group;
    vc.polygon_px = ToPixels(g, v->width_px, v->height_px, ClipAll(c.polygon_m, planes));
    if (auto it = given.find(c.id); it != given.end()) {
      vc.entrances = it->second;
    } else {
      for (const EntranceM& e : c.entrances_m)
        if (InFrontOfCamera(g, e.p1_m) && InFrontOfCamera(g, e.p2_m))
          vc.entrances.push_back({g.ToPx(e.p1_m), g.ToPx(e.p2_m)});
    }
    if (!vc.polygon_px.empty() || !vc.entrances.empty()) v->crosswalks.push_back(std::move(vc));
  }
  for (const Road& r : site.roads) {
    Road vr = r;
    vr.polygon_px = ToPixels(g, v->width_px, v->height_px, ClipAll(r.polygon_m, planes));
    if (!vr.polygon_px.empty()) v->roads.push_back(std::move(vr));
  }
  for (const Lane& l : site.lanes) {
    Lane vl = l;
    vl.centerline_px = PolylineToPixels(g, planes[4], l.centerline_m);
    if (!vl.centerline_px.empty()) v->lanes.push_back(std::move(vl));
  }
  v->label_map = RenderLabelMap(*v);
  cam.footprint_m = CameraFootprint(g, v->width_px, v->height_px);
  cam.view = std::move(v);
  return cam;
}

}  // namespace

bool InFrontOfCamera(const GroundPlane& g, const cv::Point2d& m) {
  return Side(ImageHalfPlanes(g, 1, 1)[4], m) >= 0;
}

core::Polygon2d ClipToImage(const GroundPlane& g, int width_px, int height_px,
                            const core::Polygon2d& polygon_m) {
  return ClipAll(polygon_m, ImageHalfPlanes(g, width_px, height_px));
}

core::Polygon2d CameraFootprint(const GroundPlane& g, int width_px, int height_px) {
  cv::Point2d c;
  for (const auto& p : g.points) c += p.m;
  if (!g.points.empty()) c *= 1.0 / static_cast<double>(g.points.size());
  const double r = kMaxCameraRangeM;
  const core::Polygon2d box = {
      {c.x - r, c.y - r}, {c.x + r, c.y - r}, {c.x + r, c.y + r}, {c.x - r, c.y + r}};
  return ClipAll(box, ImageHalfPlanes(g, width_px, height_px));
}

const Camera* Site::FindCamera(const std::string& id) const {
  for (const auto& c : cameras)
    if (c.id == id) return &c;
  return nullptr;
}

Site ParseSite(const YAML::Node& root, const std::string& path) {
  Site s;
  s.path = path;
  if (!root.IsMap()) throw core::Error(path + ": a site file is a YAML map");
  // A site with `cameras:` has its geometry in metres and each camera its own image: the
  // per-image keys belong under cameras[i].
  const YAML::Node cameras = root["cameras"];
  if (cameras) {
    for (const char* k : {"image_size_px", "ground_plane", "regions"})
      if (root[k])
        Fail(path, root[k], k,
             "a site with cameras: has this per camera (cameras[i]." + std::string(k) + ")");
  } else {
    ParseImageSize(path, root, "", &s);
  }
  if (root["name"]) s.name = Text(path, root["name"], "name");
  if (const YAML::Node n = root["default_ade20k"]) {
    s.default_ade20k = Integer(path, n, "default_ade20k");
    if (s.default_ade20k < 0 || s.default_ade20k > 149)
      Fail(path, n, "default_ade20k", "ADE20K class indices are 0..149");
  }
  if (const YAML::Node n = root["reference_position"])
    s.reference = ParseReferencePosition(path, n);
  if (const YAML::Node n = root["object_heights_m"]) ParseObjectHeights(path, n, &s.heights);
  if (const YAML::Node n = root["normalisers"]) ParseNormalisers(path, n, &s.norm);
  // The homography first: the other sections map their pixel geometry through it.
  if (const YAML::Node n = root["ground_plane"])
    s.ground = ParseGroundPlane(s, path, n, "ground_plane");
  std::set<std::string> ids;
  if (const YAML::Node list = root["crosswalks"]) {
    ForEachItem(path, list, "crosswalks", [&](const YAML::Node& n, const std::string& k) {
      s.crosswalks.push_back(ParseCrosswalk(s, path, n, k, &ids));
    });
  }
  if (const YAML::Node list = root["regions"]) {
    ForEachItem(path, list, "regions", [&](const YAML::Node& n, const std::string& k) {
      s.regions.push_back(ParseRegion(s, path, n, k));
    });
  }
  if (const YAML::Node list = root["roads"]) {
    ForEachItem(path, list, "roads", [&](const YAML::Node& n, const std::string& k) {
      s.roads.push_back(ParseRoad(s, path, n, k, &ids));
    });
  }
  if (const YAML::Node list = root["lanes"]) {
    ForEachItem(path, list, "lanes", [&](const YAML::Node& n, const std::string& k) {
      s.lanes.push_back(ParseLane(s, path, n, k, &ids));
    });
    // The lane graph (in metres; lanes drawn only in pixels need the ground plane for it).
    std::vector<core::LaneGraphNode> nodes;
    for (const auto& l : s.lanes) {
      if (l.centerline_m.size() < 2 && !l.next.empty())
        Fail(path, list, "lanes", "lane '" + l.id + "' has `next` but no centre-line in metres");
      if (l.centerline_m.size() >= 2)
        nodes.push_back({l.id, l.next, l.centerline_m.front(), l.centerline_m.back()});
    }
    if (nodes.size() == s.lanes.size()) {
      if (const auto p = core::CheckLaneGraph(nodes)) {
        const YAML::Node lane = list[p->lane];
        const size_t br = p->key.find('[');
        YAML::Node at = lane["next"];
        if (br != std::string::npos && at && at.IsSequence())
          at = at[std::stoul(p->key.substr(br + 1))];
        Fail(path, at ? at : lane, "lanes[" + std::to_string(p->lane) + "]." + p->key, p->what);
      }
    }
  }
  if (cameras) {
    s.multi_camera = true;
    std::set<std::string> camera_ids;
    ForEachItem(path, cameras, "cameras", [&](const YAML::Node& n, const std::string& k) {
      s.cameras.push_back(ParseCamera(s, path, n, k, &camera_ids));
    });
  } else {
    s.label_map = RenderLabelMap(s);
  }
  return s;
}

Site LoadSite(const std::string& path) {
  const YAML::Node root = core::LoadYamlFile(path, "site");
  if (!root.IsMap()) throw core::Error(path + ": a site file is a YAML map");
  std::set<std::string> known = {"name",
                                 "image_size_px",
                                 "default_ade20k",
                                 "reference_position",
                                 "object_heights_m",
                                 "normalisers",
                                 "ground_plane",
                                 "crosswalks",
                                 "regions",
                                 "roads",
                                 "lanes",
                                 "cameras"};
  for (const auto& k : OtherSectionKeys()) known.insert(k);
  CheckKeys(path, root, "", known);
  return ParseSite(root, path);
}

void CheckImageSize(const Site& site, int width_px, int height_px, const std::string& video) {
  if (width_px != site.width_px || height_px != site.height_px) {
    throw core::Error(site.path + ": image_size_px: the site is drawn for " +
                      std::to_string(site.width_px) + "x" + std::to_string(site.height_px) +
                      " but '" + video + "' is " + std::to_string(width_px) + "x" +
                      std::to_string(height_px) + " (redraw the site or use the matching video)");
  }
}

}  // namespace p2cws::site
