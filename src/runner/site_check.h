// `p2cws site check`: a site file loaded and validated, its summary, and its overlay drawn on a
// picture of each camera (docs/SITE.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace p2cws::runner {

struct SiteCheckRequest {
  std::string site;
  // Pictures of the cameras (an image or a video: its first frame, checked against the camera's
  // image_size_px). A single-camera site: at most one, "FILE". A multi-camera site: "ID=FILE",
  // one per camera at most, in any order.
  std::vector<std::string> images;
  // Single camera: the overlay image file. Multi-camera: a folder, one overlay per camera with a
  // picture, OUT/<id>.png.
  std::string out;
};

// Loads and validates the site (core::Error on any problem) and returns its summary:
//   {site, name, image_size_px, crosswalks: [ids], entrances, regions, roads, lanes,
//    ground_plane: {points, rms_error_m, max_error_m}}
// for a single-camera site; for a multi-camera one
//   {site, name, crosswalks, roads, lanes, entrances,
//    cameras: [{id, image_size_px, ground_plane, footprint_area_m2, crosswalks: [ids seen],
//               entrances, regions, roads, lanes, mask, overlay}],
//    overlaps: [{cameras: [a, b], area_m2}]}   (pairs whose footprints share ground)
// and writes the overlays asked for.
nlohmann::json CheckSite(const SiteCheckRequest& request);

}  // namespace p2cws::runner
