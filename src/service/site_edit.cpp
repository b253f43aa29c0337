#include "service/site_edit.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/yaml_file.h"
#include "site/site.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

json YamlToJson(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& e : n) a.push_back(YamlToJson(e));
      return a;
    }
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : n) o[core::KeyText(kv.first, "site")] = YamlToJson(kv.second);
      return o;
    }
    case YAML::NodeType::Scalar: {
      const std::string& s = n.Scalar();
      if (n.Tag() != "!") {  // unquoted: a number or a bool when it reads as one
        long long i;
        double d;
        if (YAML::convert<long long>::decode(n, i)) return i;
        if (YAML::convert<double>::decode(n, d) && std::isfinite(d)) return d;
        bool b;
        if (YAML::convert<bool>::decode(n, b)) return b;
      }
      return s;
    }
    default:
      return nullptr;
  }
}

YAML::Node JsonToYaml(const json& j) {
  YAML::Node n;
  if (j.is_object()) {
    n = YAML::Node(YAML::NodeType::Map);
    for (auto it = j.begin(); it != j.end(); ++it) n[it.key()] = JsonToYaml(it.value());
  } else if (j.is_array()) {
    n = YAML::Node(YAML::NodeType::Sequence);
    bool scalars = true;
    for (const auto& e : j) {
      n.push_back(JsonToYaml(e));
      scalars = scalars && !e.is_structured();
    }
    if (scalars) n.SetStyle(YAML::EmitterStyle::Flow);  // points as [u, v]
  } else if (j.is_number_integer() || j.is_number_unsigned()) {
    n = j.dump();
  } else if (j.is_number_float()) {
    const double v = j.get<double>();
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    n = std::string(buf);
  } else if (j.is_boolean()) {
    n = j.get<bool>() ? "true" : "false";
  } else if (j.is_string()) {
    n = j.get<std::string>();
  }  // null: an empty node
  return n;
}

}  // namespace

const std::vector<std::string>& EditableSiteKeys() {
  static const std::vector<std::string> k = {
      "image_size_px", "crosswalks",   "regions",           "roads",
      "lanes",         "ground_plane", "reference_position"};
  return k;
}

json ReadSiteJson(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw core::Error("site '" + path + "': " + e.what());
  }
  json site = json::object();
  for (const auto& k : EditableSiteKeys()) {
    if (root[k]) site[k] = YamlToJson(root[k]);
  }
  json out = {{"path", path}, {"site", site}};
  try {
    const site::Site s = site::LoadSite(path);
    out["ground_rms_error_m"] = s.ground ? json(s.ground->rms_error_m) : json(nullptr);
    out["ground_max_error_m"] = s.ground ? json(s.ground->max_error_m) : json(nullptr);
    out["error"] = nullptr;
  } catch (const core::Error& e) {
    out["error"] = e.what();  // an invalid file on disk is shown, not fatal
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

SiteSaveResult SaveSiteJson(const std::string& path, const json& site, bool dry_run) {
  SiteSaveResult r;
  if (!site.is_object()) {
    r.error = "expected a JSON object of site keys";
    return r;
  }
  for (auto it = site.begin(); it != site.end(); ++it) {
    const auto& keys = EditableSiteKeys();
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) {
      r.error = "'" + it.key() + "' is not a key the site editor writes";
      return r;
    }
  }
  YAML::Node root;
  try {
    root = fs::exists(path) ? YAML::LoadFile(path) : YAML::Node(YAML::NodeType::Map);
  } catch (const YAML::Exception& e) {
    r.error = "site '" + path + "': " + e.what();
    return r;
  }
  for (auto it = site.begin(); it != site.end(); ++it) {
    if (it.value().is_null() || (it.value().is_array() && it.value().empty())) {
      root.remove(it.key());
    } else {
      root[it.key()] = JsonToYaml(it.value());
    }
  }
  YAML::Emitter out;
  out << root;
  // Validate the exact bytes that would be written, from a temporary file beside the target.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) {
      r.error = "cannot write '" + tmp + "'";
      return r;
    }
    f << "# Written by the p2cws site editor (comments are not preserved).\n"
      << out.c_str() << "\n";
  }
  try {
    const site::Site s = site::LoadSite(tmp);
    if (s.ground) {
      r.ground_rms_error_m = s.ground->rms_error_m;
      r.ground_max_error_m = s.ground->max_error_m;
    }
  } catch (const core::Error& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    std::string msg = e.what();
    if (msg.rfind(tmp, 0) == 0) msg = "edited site" + msg.substr(tmp.size());  // name the edit
    r.error = msg;
    return r;
  }
  std::error_code ec;
  if (dry_run) {
    fs::remove(tmp, ec);
    r.ok = true;
    return r;
  }
  if (fs::exists(path))
    fs::copy_file(path, path + ".bak", fs::copy_options::overwrite_existing, ec);
  fs::rename(tmp, path, ec);
  if (ec) {
    r.error = "cannot replace '" + path + "': " + ec.message();
    return r;
  }
  r.ok = true;
  return r;
}

}  // namespace p2cws::service
