// Site editing for the dashboard's editor: the site keys of a site YAML file as JSON (the same
// keys, docs/SITE.md), and saving an edited JSON back into the file — validated by
// site::LoadSite before it replaces anything, so the editor can never write an invalid site.
//
// Contract
//   Inputs : a site YAML path; for saving, a JSON object with (a subset of) the site keys the
//            editor manages: image_size_px, crosswalks, regions, roads, lanes, ground_plane,
//            reference_position. Keys not given keep their value from the file; other sections
//            of the file (detector:, schedule:, ...) are kept as they are.
//   Outputs: SiteSaveResult with the validation error (LoadSite's "FILE:LINE: KEY: ...",
//            rewritten to name the key in the edited document) or the fitted ground plane's
//            reprojection error. The old file is kept as FILE.bak.
//   Errors : ReadSiteJson throws core::Error when the file cannot be read or parsed; SaveSiteJson
//            never throws (the result carries the error). YAML comments are not preserved.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace p2cws::service {

// The site keys the editor reads and writes.
const std::vector<std::string>& EditableSiteKeys();

// {"path": ..., "site": {site keys as JSON}, "ground_rms_error_m": x|null, "ground_max_error_m"}
nlohmann::json ReadSiteJson(const std::string& path);

struct SiteSaveResult {
  bool ok = false;
  std::string error;               // when !ok
  double ground_rms_error_m = -1;  // -1: no ground plane
  double ground_max_error_m = -1;
  nlohmann::json ToJson() const;
};
// dry_run: validate only, write nothing.
SiteSaveResult SaveSiteJson(const std::string& path, const nlohmann::json& site, bool dry_run);

}  // namespace p2cws::service
