// Site editing for the dashboard's editor: the site keys of a site YAML file as JSON (the same
// keys, docs/SITE.md), and saving an edited JSON back into the file — validated by
// site::LoadSite before it replaces anything, so the editor can never write an invalid site.
//
// Contract
//   Inputs : a site YAML path; for saving, a JSON object with (a subset of) the site keys the
//            editor manages: image_size_px, crosswalks, regions, roads, lanes, ground_plane,
//            reference_position. Keys not given keep their value from the file; other sections
//            of the file (detector:, schedule:, ...) are kept as they are. Nesting deeper than
//            kMaxSiteJsonDepth (service/site_json.h) is refused.
//   Outputs: SiteSaveResult with the validation error (LoadSite's "FILE:LINE: KEY: ...",
//            rewritten to name the key in the edited document), the caller's check's reason, a
//            write error, or the fitted ground plane's reprojection error. The file is replaced
//            the careful way of service/atomic_file.h (every write checked, fsync, verified
//            bytes, rename, directory fsync); the old file, when it is a valid site, is kept as
//            FILE.bak (written the same way). Messages name files by their name only, never
//            their directory (they are shown to HTTP clients).
//   Errors : ReadSiteJson throws core::Error when the file cannot be read or parsed; SaveSiteJson
//            never throws (the result carries the error). YAML comments are not preserved.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "service/site_json.h"

namespace p2cws::site {
struct Site;
}

namespace p2cws::service {

class FileOps;

// {"file": name (no directory), "site": {site keys as JSON}, "ground_rms_error_m": x|null,
//  "ground_max_error_m", "error": the file's validation error|null}
nlohmann::json ReadSiteJson(const std::string& path);

struct SiteSaveResult {
  bool ok = false;
  std::string error;               // when !ok
  double ground_rms_error_m = -1;  // -1: no ground plane
  double ground_max_error_m = -1;
  nlohmann::json ToJson() const;
};

// A check of a valid site against the running unit (e.g. the camera's image size): "" when it
// fits, else the reason it is refused.
using SiteCheck = std::function<std::string(const site::Site&)>;

// dry_run: validate (and check) only; the site file and its .bak are not touched. `ops`: the
// file system calls (null: the real ones; tests inject failures).
SiteSaveResult SaveSiteJson(const std::string& path, const nlohmann::json& site, bool dry_run,
                            const SiteCheck& check = {}, FileOps* ops = nullptr);

}  // namespace p2cws::service
