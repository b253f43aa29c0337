#include "runner/site_check.h"

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/annotate.h"
#include "io/video_source.h"
#include "runner/sinks.h"
#include "site/site.h"

namespace p2cws::runner {

nlohmann::json CheckSite(const std::string& site_path, const std::string& image,
                         const std::string& out) {
  const site::Site s = site::LoadSite(site_path);
  nlohmann::json j = {
      {"site", site_path}, {"name", s.name}, {"image_size_px", {s.width_px, s.height_px}}};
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
  j["crosswalks"] = cws;
  j["entrances"] = entrances;
  j["regions"] = regions;
  j["roads"] = roads;
  j["lanes"] = lanes;
  if (s.ground)
    j["ground_plane"] = {{"points", s.ground->points.size()},
                         {"rms_error_m", s.ground->rms_error_m},
                         {"max_error_m", s.ground->max_error_m}};
  if (!image.empty()) {
    io::VideoSourceConfig sc;
    sc.uri = image;
    auto src = io::VideoSource::Open(sc);
    core::Frame f;
    if (!src->Read(&f)) throw core::Error("site check: cannot read a frame from '" + image + "'");
    site::CheckImageSize(s, f.image_bgr.cols, f.image_bgr.rows, image);
    if (!out.empty()) {
      io::Annotator ann;
      ann.SetOverlay(MakeSiteOverlay(s));
      cv::Mat canvas = f.image_bgr.clone();
      ann.Draw(core::FrameResult{}, s.name, &canvas);
      if (!cv::imwrite(out, canvas)) throw core::Error("site check: cannot write '" + out + "'");
    }
  }
  return j;
}

}  // namespace p2cws::runner
