#include "service/site_edit.h"

#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "core/yaml_file.h"
#include "service/atomic_file.h"
#include "site/site.h"

namespace p2cws::service {
namespace {

using nlohmann::json;

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// `msg` with the directory of `path` taken out of every mention of it (and of FILE.tmp/.bak).
std::string NameOnly(std::string msg, const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return msg;
  const std::string dir = path.substr(0, slash + 1);
  for (size_t at = msg.find(dir); at != std::string::npos; at = msg.find(dir, at)) {
    msg.erase(at, dir.size());
  }
  return msg;
}

bool IsValidSite(const std::string& path) {
  try {
    site::LoadSite(path);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

// Validates the staged file (LoadSite) and the caller's check; fills the reprojection error.
std::string CheckStaged(const std::string& tmp, const SiteCheck& check, SiteSaveResult* r) {
  try {
    const site::Site s = site::LoadSite(tmp);
    if (s.ground) {
      r->ground_rms_error_m = s.ground->rms_error_m;
      r->ground_max_error_m = s.ground->max_error_m;
    }
    return check ? check(s) : "";
  } catch (const std::exception& e) {
    std::string msg = e.what();
    if (msg.rfind(tmp, 0) == 0) msg = "edited site" + msg.substr(tmp.size());  // name the edit
    return msg;
  }
}

SiteSaveResult Save(const std::string& path, const json& site, bool dry_run, const SiteCheck& check,
                    FileOps& ops) {
  SiteSaveResult r;
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  std::string old_bytes, error;
  YAML::Node root;
  if (exists) {
    if (!ReadWholeFile(path, &old_bytes, &error)) {
      r.error = error;
      return r;
    }
    try {
      root = YAML::Load(old_bytes);
    } catch (const YAML::Exception& e) {
      r.error = "site '" + path + "': " + e.what();
      return r;
    }
  }
  const EditedDocument doc = EditedSiteDocument(root, site);
  if (!doc.ok) {
    r.error = doc.error;
    return r;
  }
  // Validate the exact bytes on disk, from a temporary file beside the target.
  const std::string tmp = path + ".tmp";
  error = StageFile(tmp, doc.text, path, ops);
  if (error.empty()) error = CheckStaged(tmp, check, &r);
  if (error.empty() && !dry_run && exists && IsValidSite(path)) {
    // Only a good site becomes the backup: a broken file never replaces the last good .bak.
    error = WriteFileAtomically(path + ".bak", old_bytes, &ops);
    if (!error.empty()) error = "cannot keep the backup: " + error + "; the site is unchanged";
  }
  if (!error.empty() || dry_run) {
    ::unlink(tmp.c_str());
    r.error = error;
    r.ok = error.empty();
    return r;
  }
  r.error = CommitFile(tmp, path, doc.text, ops);
  r.ok = r.error.empty();
  return r;
}

}  // namespace

json ReadSiteJson(const std::string& path) {
  YAML::Node root;
  try {
    root = core::LoadYamlFile(path, "site");
  } catch (const core::Error& e) {
    throw core::Error(NameOnly(e.what(), path));
  }
  json site = json::object();
  try {
    for (const auto& k : EditableSiteKeys()) {
      if (root[k]) site[k] = YamlToJson(root[k]);
    }
  } catch (const std::exception& e) {
    throw core::Error("site '" + BaseName(path) + "': " + e.what());
  }
  json out = {{"file", BaseName(path)}, {"site", site}};
  try {
    const site::Site s = site::LoadSite(path);
    out["ground_rms_error_m"] = s.ground ? json(s.ground->rms_error_m) : json(nullptr);
    out["ground_max_error_m"] = s.ground ? json(s.ground->max_error_m) : json(nullptr);
    out["error"] = nullptr;
  } catch (const core::Error& e) {
    out["error"] = NameOnly(e.what(), path);  // an invalid file on disk is shown, not fatal
  }
  return out;
}

json SiteSaveResult::ToJson() const {
  return {
      {"ok", ok},
      {"error", ok ? json(nullptr) : json(error)},
      {"ground_rms_error_m", ground_rms_error_m >= 0 ? json(ground_rms_error_m) : json(nullptr)},
      {"ground_max_error_m", ground_max_error_m >= 0 ? json(ground_max_error_m) : json(nullptr)}};
}

SiteSaveResult SaveSiteJson(const std::string& path, const json& site, bool dry_run,
                            const SiteCheck& check, FileOps* ops) {
  SiteSaveResult r;
  try {
    r = Save(path, site, dry_run, check, ops ? *ops : SystemFileOps());
  } catch (const std::exception& e) {
    r = SiteSaveResult{};
    r.error = std::string("cannot save the site: ") + e.what();
  }
  if (!r.ok) r.error = NameOnly(r.error, path);
  return r;
}

}  // namespace p2cws::service
