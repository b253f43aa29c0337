// `p2cws site check`: a site file loaded and validated, its summary, and its overlay drawn on a
// picture of the camera (docs/SITE.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace p2cws::runner {

// Loads and validates `site_path` (core::Error on any problem), returns a summary {name,
// image_size_px, crosswalks: [ids], entrances, regions, roads, lanes, ground_plane: {points,
// rms_error_m, max_error_m}}; with `image` (a picture or a video, its first frame; checked
// against image_size_px) and `out`, writes the overlay drawn on it.
nlohmann::json CheckSite(const std::string& site_path, const std::string& image,
                         const std::string& out);

}  // namespace p2cws::runner
