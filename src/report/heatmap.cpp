#include "report/heatmap.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace p2cws::report {
namespace {

// Level colours (BGR) of the SVG figures: advisory yellow, warning orange, imminent red.
const cv::Scalar kLevelBgr[3] = {{0, 196, 242}, {0, 133, 242}, {32, 32, 214}};
const cv::Scalar kCrosswalkBgr{255, 255, 255};
const cv::Scalar kLaneBgr{230, 200, 120};
const cv::Scalar kGridBgr{90, 90, 90};
const cv::Scalar kPlainBackgroundBgr{48, 48, 48};
constexpr double kSplatRadiusSigmas = 3;  // a splat is cut off beyond 3 sigma (0.01 of its peak)

std::vector<cv::Point2d> Points(const nlohmann::json& j, const std::string& what) {
  std::vector<cv::Point2d> pts;
  if (!j.is_array()) throw core::Error(what + ": not an array of [x, y] points");
  for (const auto& p : j) {
    if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number()) {
      throw core::Error(what + ": a point is not [x, y] in metres");
    }
    pts.emplace_back(p[0].get<double>(), p[1].get<double>());
  }
  return pts;
}

std::vector<SiteGeometry::Shape> Shapes(const nlohmann::json& j, const std::string& key,
                                        const std::vector<std::string>& point_keys,
                                        const std::string& what) {
  std::vector<SiteGeometry::Shape> shapes;
  if (!j.contains(key)) return shapes;
  if (!j[key].is_array()) throw core::Error(what + ": " + key + " is not an array");
  for (size_t i = 0; i < j[key].size(); ++i) {
    const auto& e = j[key][i];
    const std::string where = what + ": " + key + "[" + std::to_string(i) + "]";
    if (!e.is_object()) throw core::Error(where + " is not an object");
    SiteGeometry::Shape s;
    if (e.contains("id") && e["id"].is_string()) s.id = e["id"].get<std::string>();
    for (const auto& pk : point_keys) {
      if (e.contains(pk)) {
        s.points_m = Points(e[pk], where + "." + pk);
        break;
      }
    }
    if (!s.points_m.empty()) shapes.push_back(std::move(s));
  }
  return shapes;
}

cv::Point ToCv(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

// Colour-mapped heat blended over `bgr`: opacity max_alpha * density, none where there is none.
void BlendHeat(cv::Mat& bgr, const cv::Mat& heat, double max_alpha) {
  cv::Mat heat8, colour;
  heat.convertTo(heat8, CV_8U, 255.0);
  cv::applyColorMap(heat8, colour, cv::COLORMAP_JET);
  for (int r = 0; r < bgr.rows; ++r) {
    const float* h = heat.ptr<float>(r);
    const cv::Vec3b* c = colour.ptr<cv::Vec3b>(r);
    cv::Vec3b* o = bgr.ptr<cv::Vec3b>(r);
    for (int col = 0; col < bgr.cols; ++col) {
      const double a = max_alpha * h[col];
      if (a <= 0) continue;
      for (int k = 0; k < 3; ++k) {
        o[col][k] = cv::saturate_cast<uchar>((1 - a) * o[col][k] + a * c[col][k]);
      }
    }
  }
}

void DrawDot(cv::Mat& img, const cv::Point2d& px, int level) {
  cv::circle(img, ToCv(px), 4, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
  cv::circle(img, ToCv(px), 3, kLevelBgr[std::clamp(level, 0, 2)], cv::FILLED, cv::LINE_AA);
}

void Label(cv::Mat& img, const std::string& text, const cv::Point& at) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
}

void WritePng(const std::string& path, const cv::Mat& img) {
  if (!cv::imwrite(path, img)) throw core::Error(path + ": cannot write the PNG");
}

}  // namespace

SiteGeometry ParseSiteJson(const std::string& json, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw core::Error(what + ": site_json is not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw core::Error(what + ": site_json is not a JSON object");
  SiteGeometry g;
  g.crosswalks = Shapes(j, "crosswalks", {"polygon_m"}, what + ": site_json");
  g.lanes = Shapes(j, "lanes", {"centerline_m", "polygon_m"}, what + ": site_json");
  return g;
}

cv::Matx33d ParsePxToM(const std::string& json, const std::string& what) {
  std::vector<double> v;
  try {
    const auto j = nlohmann::json::parse(json);
    if (!j.is_array()) throw core::Error(what + ": px_to_m is not a JSON array");
    for (const auto& e : j) {
      if (e.is_array()) {
        for (const auto& x : e) v.push_back(x.get<double>());
      } else {
        v.push_back(e.get<double>());
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw core::Error(what + ": px_to_m is not a JSON 3x3 matrix (" + e.what() + ")");
  }
  if (v.size() != 9)
    throw core::Error(what + ": px_to_m has " + std::to_string(v.size()) +
                      " numbers, a 3x3 matrix has 9");
  cv::Matx33d h(v.data());
  if (std::fabs(cv::determinant(h)) < 1e-15) throw core::Error(what + ": px_to_m is singular");
  return h;
}

GroundPlane MakeGroundPlane(const cv::Matx33d& px_to_m, const cv::Size& image_size) {
  GroundPlane g;
  g.px_to_m = px_to_m;
  g.m_to_px = px_to_m.inv();
  const cv::Vec3d bottom = px_to_m * cv::Vec3d(image_size.width / 2.0, image_size.height - 1.0, 1);
  g.front_sign = bottom[2] < 0 ? -1 : 1;
  return g;
}

std::optional<cv::Point2d> MetresToPixel(const GroundPlane& plane, const cv::Point2d& m) {
  const cv::Vec3d p = plane.m_to_px * cv::Vec3d(m.x, m.y, 1);
  if (p[2] * plane.front_sign <= 0) return std::nullopt;
  return cv::Point2d(p[0] / p[2], p[1] / p[2]);
}

cv::Point2d PixelToMetres(const GroundPlane& plane, const cv::Point2d& px) {
  const cv::Vec3d m = plane.px_to_m * cv::Vec3d(px.x, px.y, 1);
  return {m[0] / m[2], m[1] / m[2]};
}

cv::Matx33d BevGrid::MetresToBev() const {
  return {px_per_m, 0, -x_min_m * px_per_m, 0, -px_per_m, y_max_m * px_per_m, 0, 0, 1};
}
cv::Point2d BevGrid::ToBev(const cv::Point2d& m) const {
  return {(m.x - x_min_m) * px_per_m, (y_max_m - m.y) * px_per_m};
}
cv::Point2d BevGrid::ToMetres(const cv::Point2d& bev_px) const {
  return {x_min_m + bev_px.x / px_per_m, y_max_m - bev_px.y / px_per_m};
}

BevGrid MakeBevGrid(const std::vector<cv::Point2d>& points_m, const HeatmapConfig& config) {
  double x0 = -config.empty_extent_m / 2, x1 = config.empty_extent_m / 2;
  double y0 = x0, y1 = x1;
  if (!points_m.empty()) {
    x0 = x1 = points_m[0].x;
    y0 = y1 = points_m[0].y;
    for (const auto& p : points_m) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
    x0 -= config.bev_margin_m, x1 += config.bev_margin_m;
    y0 -= config.bev_margin_m, y1 += config.bev_margin_m;
  }
  BevGrid g;
  const double side_m = std::max(x1 - x0, y1 - y0);
  g.px_per_m = std::min(config.bev_px_per_m, config.bev_max_side_px / side_m);
  g.x_min_m = x0;
  g.y_max_m = y1;
  g.width_px = std::max(1, static_cast<int>(std::ceil((x1 - x0) * g.px_per_m)));
  g.height_px = std::max(1, static_cast<int>(std::ceil((y1 - y0) * g.px_per_m)));
  return g;
}

cv::Mat WarpToBev(const cv::Mat& image_bgr, const GroundPlane& plane, const BevGrid& grid) {
  const cv::Matx33d px_to_bev = grid.MetresToBev() * plane.px_to_m;
  cv::Mat bev;
  cv::warpPerspective(image_bgr, bev, cv::Mat(px_to_bev), cv::Size(grid.width_px, grid.height_px),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
  // warpPerspective samples the image at m_to_px * metres(c, r) divided by w; beyond the horizon
  // w has the other sign and the division lands back inside the image (a mirrored sky): blank.
  const cv::Matx33d bev_to_m = grid.MetresToBev().inv();
  const cv::Matx13d w_row =
      cv::Matx13d(plane.m_to_px(2, 0), plane.m_to_px(2, 1), plane.m_to_px(2, 2)) * bev_to_m;
  for (int r = 0; r < bev.rows; ++r) {
    cv::Vec3b* row = bev.ptr<cv::Vec3b>(r);
    for (int c = 0; c < bev.cols; ++c) {
      const double w = w_row(0, 0) * c + w_row(0, 1) * r + w_row(0, 2);
      if (w * plane.front_sign <= 0) row[c] = cv::Vec3b(0, 0, 0);
    }
  }
  return bev;
}

cv::Mat SplatHeat(const cv::Size& size, const std::vector<cv::Point2d>& points_px,
                  double sigma_px) {
  cv::Mat heat = cv::Mat::zeros(size, CV_32F);
  const int radius = static_cast<int>(std::ceil(kSplatRadiusSigmas * sigma_px));
  const double inv_two_var = 1.0 / (2 * sigma_px * sigma_px);
  for (const auto& p : points_px) {
    const int cx = static_cast<int>(std::lround(p.x)), cy = static_cast<int>(std::lround(p.y));
    for (int r = std::max(0, cy - radius); r <= std::min(size.height - 1, cy + radius); ++r) {
      float* row = heat.ptr<float>(r);
      for (int c = std::max(0, cx - radius); c <= std::min(size.width - 1, cx + radius); ++c) {
        const double d2 = (c - p.x) * (c - p.x) + (r - p.y) * (r - p.y);
        row[c] += static_cast<float>(std::exp(-d2 * inv_two_var));
      }
    }
  }
  double max_v = 0;
  cv::minMaxLoc(heat, nullptr, &max_v);
  if (max_v > 0) heat /= max_v;
  return heat;
}

CameraHeatmaps WriteCameraHeatmaps(const CameraRow* camera, const std::vector<HeatPoint>& points,
                                   const std::string& dir, const std::string& stem,
                                   const HeatmapConfig& config) {
  CameraHeatmaps out;
  const std::string what =
      camera != nullptr ? camera->source + ": camera " + camera->rsu_id + "/" + camera->camera
                        : "camera " + stem;
  SiteGeometry site;
  std::optional<GroundPlane> plane;
  cv::Mat image;
  double image_scale = 1;  // decoded image pixels per px_to_m pixel (a downscaled frame)
  if (camera == nullptr) {
    out.notes.emplace_back("no cameras row: the conflict points alone, on a plain bird's-eye view");
  } else {
    try {
      site = ParseSiteJson(camera->site_json, what);
    } catch (const core::Error& e) {
      out.notes.push_back(std::string(e.what()) + ": no polygons drawn");
    }
    if (!camera->image_jpeg.empty()) {
      image = cv::imdecode(camera->image_jpeg, cv::IMREAD_COLOR);
      if (image.empty()) out.notes.emplace_back("the camera image could not be decoded");
    } else {
      out.notes.emplace_back("no camera image");
    }
    if (!image.empty() && camera->width_px > 0) {
      image_scale = static_cast<double>(image.cols) / camera->width_px;
    }
    if (camera->px_to_m) {
      try {
        plane = MakeGroundPlane(ParsePxToM(*camera->px_to_m, what),
                                cv::Size(camera->width_px, camera->height_px));
      } catch (const core::Error& e) {
        out.notes.emplace_back(e.what());
      }
    } else {
      out.notes.emplace_back("no ground plane (px_to_m)");
    }
  }

  // --- on the camera image ---
  if (!image.empty() && plane) {
    std::vector<cv::Point2d> px;
    cv::Mat canvas = image.clone();
    std::vector<std::pair<cv::Point2d, int>> dots;
    for (const auto& p : points) {
      const auto q = MetresToPixel(*plane, p.m);
      if (!q) continue;
      const cv::Point2d s = *q * image_scale;
      if (s.x < 0 || s.y < 0 || s.x >= canvas.cols || s.y >= canvas.rows) continue;
      px.push_back(s);
      dots.emplace_back(s, p.level);
    }
    out.points_on_image = static_cast<int>(px.size());
    BlendHeat(canvas, SplatHeat(canvas.size(), px, config.image_sigma_px * image_scale),
              config.max_alpha);
    for (const auto& cw : site.crosswalks) {
      std::vector<cv::Point> poly;
      for (const auto& m : cw.points_m) {
        const auto q = MetresToPixel(*plane, m);
        if (!q) break;
        poly.push_back(ToCv(*q * image_scale));
      }
      if (poly.size() != cw.points_m.size()) continue;  // partly beyond the horizon
      cv::polylines(canvas, poly, true, kCrosswalkBgr, 2, cv::LINE_AA);
    }
    for (const auto& [p, level] : dots) DrawDot(canvas, p, level);
    out.image_png = stem + "_image.png";
    WritePng(dir + "/" + out.image_png, canvas);
  } else if (!image.empty()) {
    out.notes.emplace_back("the points cannot be placed on the camera image without px_to_m");
  }

  // --- bird's-eye view ---
  std::vector<cv::Point2d> extent;
  extent.reserve(points.size());
  for (const auto& p : points) extent.push_back(p.m);
  for (const auto& s : site.crosswalks)
    extent.insert(extent.end(), s.points_m.begin(), s.points_m.end());
  for (const auto& s : site.lanes)
    extent.insert(extent.end(), s.points_m.begin(), s.points_m.end());
  const BevGrid grid = MakeBevGrid(extent, config);
  cv::Mat bev;
  if (!image.empty() && plane) {
    // The warp works in px_to_m's pixels: bring a downscaled image back to that size first.
    cv::Mat full = image;
    if (image_scale != 1) cv::resize(image, full, cv::Size(camera->width_px, camera->height_px));
    bev = WarpToBev(full, *plane, grid);
  } else {
    bev = cv::Mat(grid.height_px, grid.width_px, CV_8UC3, kPlainBackgroundBgr);
    out.notes.emplace_back(
        "bird's-eye view drawn from the site geometry only (no camera image "
        "warped)");
  }
  const double ppm = grid.px_per_m;
  for (double x = std::ceil(grid.x_min_m / config.bev_grid_m) * config.bev_grid_m;
       x <= grid.x_min_m + grid.width_px / ppm; x += config.bev_grid_m) {
    const int c = static_cast<int>(std::lround(grid.ToBev({x, 0}).x));
    cv::line(bev, {c, 0}, {c, bev.rows - 1}, kGridBgr, 1);
  }
  for (double y =
           std::ceil((grid.y_max_m - grid.height_px / ppm) / config.bev_grid_m) * config.bev_grid_m;
       y <= grid.y_max_m; y += config.bev_grid_m) {
    const int r = static_cast<int>(std::lround(grid.ToBev({0, y}).y));
    cv::line(bev, {0, r}, {bev.cols - 1, r}, kGridBgr, 1);
  }
  std::vector<cv::Point2d> bev_px;
  bev_px.reserve(points.size());
  for (const auto& p : points) bev_px.push_back(grid.ToBev(p.m));
  out.points_on_bev = static_cast<int>(bev_px.size());
  BlendHeat(bev, SplatHeat(bev.size(), bev_px, config.sigma_m * ppm), config.max_alpha);
  for (const auto& lane : site.lanes) {
    std::vector<cv::Point> line;
    for (const auto& m : lane.points_m) line.push_back(ToCv(grid.ToBev(m)));
    cv::polylines(bev, line, false, kLaneBgr, 1, cv::LINE_AA);
  }
  for (const auto& cw : site.crosswalks) {
    std::vector<cv::Point> poly;
    for (const auto& m : cw.points_m) poly.push_back(ToCv(grid.ToBev(m)));
    cv::polylines(bev, poly, true, kCrosswalkBgr, 2, cv::LINE_AA);
    if (!cw.id.empty()) Label(bev, cw.id, poly.front() + cv::Point(4, -4));
  }
  for (size_t i = 0; i < points.size(); ++i) DrawDot(bev, bev_px[i], points[i].level);
  char scale[96];
  std::snprintf(scale, sizeof scale, "x east, y north; grid %.0f m; %.1f px/m", config.bev_grid_m,
                ppm);
  Label(bev, scale, {6, bev.rows - 8});
  out.bev_png = stem + "_bev.png";
  WritePng(dir + "/" + out.bev_png, bev);
  return out;
}

}  // namespace p2cws::report
