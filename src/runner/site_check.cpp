#include "runner/site_check.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/annotate.h"
#include "io/video_source.h"
#include "runner/sinks.h"
#include "site/site.h"

namespace p2cws::runner {

namespace {

nlohmann::json GroundJson(const site::GroundPlane& g) {
  return {
      {"points", g.points.size()}, {"rms_error_m", g.rms_error_m}, {"max_error_m", g.max_error_m}};
}

// What one image (a single-camera site, or one camera's view) holds.
void DescribeView(const site::Site& s, nlohmann::json* j) {
  nlohmann::json cws = nlohmann::json::array(), regions = nlohmann::json::array(),
                 roads = nlohmann::json::array(), lanes = nlohmann::json::array();
  int entrances = 0;
  for (const auto& c : s.crosswalks) {
    cws.push_back(c.id);
    entrances += static_cast<int>(c.entrances.size());
  }
  for (const auto& r : s.regions) regions.push_back({{"label", r.label}, {"ade20k", r.ade20k}});
  for (const auto& r : s.roads) roads.push_back(r.id);
  for (const auto& l : s.lanes) lanes.push_back(l.id);
  (*j)["image_size_px"] = {s.width_px, s.height_px};
  (*j)["crosswalks"] = cws;
  (*j)["entrances"] = entrances;
  (*j)["regions"] = regions;
  (*j)["roads"] = roads;
  (*j)["lanes"] = lanes;
  if (s.ground) (*j)["ground_plane"] = GroundJson(*s.ground);
}

// The first frame of `uri`, checked against the view's image size.
cv::Mat ReadPicture(const site::Site& view, const std::string& uri) {
  io::VideoSourceConfig sc;
  sc.uri = uri;
  auto src = io::VideoSource::Open(sc);
  core::Frame f;
  if (!src->Read(&f)) throw core::Error("site check: cannot read a frame from '" + uri + "'");
  site::CheckImageSize(view, f.image_bgr.cols, f.image_bgr.rows, uri);
  return f.image_bgr;
}

void WriteOverlay(const site::Site& view, const core::Polygon2d& mask_px, const cv::Mat& picture,
                  const std::string& out) {
  io::Annotator ann;
  io::SiteOverlay overlay = MakeSiteOverlay(view);
  if (!mask_px.empty()) overlay.areas.push_back({"mask", mask_px, {40, 40, 40}});
  ann.SetOverlay(overlay);
  cv::Mat canvas = picture.clone();
  ann.Draw(core::FrameResult{}, view.name, &canvas);
  if (!cv::imwrite(out, canvas)) throw core::Error("site check: cannot write '" + out + "'");
}

nlohmann::json CheckMultiCamera(const site::Site& s, const SiteCheckRequest& r) {
  nlohmann::json j = {{"site", r.site}, {"name", s.name}};
  nlohmann::json cws = nlohmann::json::array(), roads = nlohmann::json::array(),
                 lanes = nlohmann::json::array();
  int entrances = 0;
  for (const auto& c : s.crosswalks) {
    cws.push_back(c.id);
    entrances += static_cast<int>(c.entrances_m.size());
  }
  for (const auto& x : s.roads) roads.push_back(x.id);
  for (const auto& x : s.lanes) lanes.push_back(x.id);
  j["crosswalks"] = cws;
  j["entrances"] = entrances;
  j["roads"] = roads;
  j["lanes"] = lanes;
  // "ID=FILE" pictures, each id a camera of the site, once.
  std::map<std::string, std::string> pictures;
  for (const std::string& arg : r.images) {
    const size_t eq = arg.find('=');
    if (eq == std::string::npos || eq == 0)
      throw core::Error("site check: --image '" + arg + "': a site with cameras takes ID=FILE");
    const std::string id = arg.substr(0, eq);
    if (!s.FindCamera(id))
      throw core::Error("site check: --image '" + arg + "': no camera '" + id + "' in " + r.site);
    if (!pictures.emplace(id, arg.substr(eq + 1)).second)
      throw core::Error("site check: --image: camera '" + id + "' given twice");
  }
  if (!r.out.empty() && !pictures.empty()) std::filesystem::create_directories(r.out);
  nlohmann::json cams = nlohmann::json::array();
  for (const site::Camera& cam : s.cameras) {
    nlohmann::json c = {{"id", cam.id}};
    DescribeView(*cam.view, &c);
    // The crosswalks this camera sees (a view also keeps the off-image entrances of the others,
    // for its pedestrians' distance features).
    nlohmann::json seen = nlohmann::json::array();
    for (const auto& cw : cam.view->crosswalks)
      if (!cw.polygon_px.empty()) seen.push_back(cw.id);
    c["crosswalks"] = seen;
    c["footprint_area_m2"] = std::abs(core::SignedArea(cam.footprint_m));
    c["mask"] = !cam.mask_px.empty();
    if (auto it = pictures.find(cam.id); it != pictures.end()) {
      const cv::Mat picture = ReadPicture(*cam.view, it->second);
      if (!r.out.empty()) {
        const std::string file = (std::filesystem::path(r.out) / (cam.id + ".png")).string();
        WriteOverlay(*cam.view, cam.mask_px, picture, file);
        c["overlay"] = file;
      }
    }
    cams.push_back(c);
  }
  j["cameras"] = cams;
  // Shared ground of each pair of cameras: one footprint clipped by the other camera's image.
  nlohmann::json overlaps = nlohmann::json::array();
  for (size_t a = 0; a < s.cameras.size(); ++a) {
    for (size_t b = a + 1; b < s.cameras.size(); ++b) {
      const site::Site& vb = *s.cameras[b].view;
      const core::Polygon2d both =
          site::ClipToImage(*vb.ground, vb.width_px, vb.height_px, s.cameras[a].footprint_m);
      const double area = std::abs(core::SignedArea(both));
      if (area > 0)
        overlaps.push_back({{"cameras", {s.cameras[a].id, s.cameras[b].id}}, {"area_m2", area}});
    }
  }
  j["overlaps"] = overlaps;
  return j;
}

}  // namespace

nlohmann::json CheckSite(const SiteCheckRequest& r) {
  const site::Site s = site::LoadSite(r.site);
  if (s.MultiCamera()) return CheckMultiCamera(s, r);
  nlohmann::json j = {{"site", r.site}, {"name", s.name}};
  DescribeView(s, &j);
  if (r.images.size() > 1)
    throw core::Error("site check: " + r.site + " is a single-camera site: one --image at most");
  if (!r.images.empty()) {
    const cv::Mat picture = ReadPicture(s, r.images.front());
    if (!r.out.empty()) WriteOverlay(s, {}, picture, r.out);
  }
  return j;
}

}  // namespace p2cws::runner
