#include "service/site_json.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/yaml_file.h"

namespace p2cws::service {
namespace {

using nlohmann::json;

[[noreturn]] void TooDeep(int max_depth) {
  throw core::Error("nested deeper than " + std::to_string(max_depth) + " levels");
}

json YamlToJsonAt(const YAML::Node& n, int depth, int max_depth) {
  switch (n.Type()) {
    case YAML::NodeType::Sequence: {
      if (depth >= max_depth) TooDeep(max_depth);
      json a = json::array();
      for (const auto& e : n) a.push_back(YamlToJsonAt(e, depth + 1, max_depth));
      return a;
    }
    case YAML::NodeType::Map: {
      if (depth >= max_depth) TooDeep(max_depth);
      json o = json::object();
      for (const auto& kv : n) {
        o[core::KeyText(kv.first, "site")] = YamlToJsonAt(kv.second, depth + 1, max_depth);
      }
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

YAML::Node JsonToYamlAt(const json& j, int depth, int max_depth) {
  YAML::Node n;
  if (j.is_structured() && depth >= max_depth) TooDeep(max_depth);
  if (j.is_object()) {
    n = YAML::Node(YAML::NodeType::Map);
    for (auto it = j.begin(); it != j.end(); ++it) {
      n[it.key()] = JsonToYamlAt(it.value(), depth + 1, max_depth);
    }
  } else if (j.is_array()) {
    n = YAML::Node(YAML::NodeType::Sequence);
    bool scalars = true;
    for (const auto& e : j) {
      n.push_back(JsonToYamlAt(e, depth + 1, max_depth));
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

int JsonNestingDepth(std::string_view text, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped character, whatever it is
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

int JsonDepth(const json& j, int limit) {
  if (!j.is_structured()) return 0;
  if (limit <= 0) return 1;  // deeper than the limit: stop here
  int deepest = 0;
  for (const auto& e : j) deepest = std::max(deepest, JsonDepth(e, limit - 1));
  return 1 + deepest;
}

const std::vector<std::string>& EditableSiteKeys() {
  static const std::vector<std::string> k = {
      "image_size_px", "crosswalks",   "regions",           "roads",
      "lanes",         "ground_plane", "reference_position"};
  return k;
}

json YamlToJson(const YAML::Node& n, int max_depth) { return YamlToJsonAt(n, 0, max_depth); }

YAML::Node JsonToYaml(const json& j, int max_depth) { return JsonToYamlAt(j, 0, max_depth); }

EditedDocument EditedSiteDocument(const YAML::Node& file_root, const json& site) {
  EditedDocument d;
  if (!site.is_object()) {
    d.error = "expected a JSON object of site keys";
    return d;
  }
  const auto& keys = EditableSiteKeys();
  for (auto it = site.begin(); it != site.end(); ++it) {
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) {
      d.error = "'" + it.key() + "' is not a key the site editor writes";
      return d;
    }
  }
  if (file_root && !file_root.IsNull() && !file_root.IsMap()) {
    d.error = "the site file is not a YAML map";
    return d;
  }
  // A deep copy: the caller's node is not changed.
  YAML::Node root =
      file_root && file_root.IsMap() ? YAML::Clone(file_root) : YAML::Node(YAML::NodeType::Map);
  try {
    for (auto it = site.begin(); it != site.end(); ++it) {
      if (it.value().is_null() || (it.value().is_array() && it.value().empty())) {
        root.remove(it.key());
      } else {
        // The key itself is one level: the value may nest kMaxSiteJsonDepth - 1 deeper.
        root[it.key()] = JsonToYaml(it.value(), kMaxSiteJsonDepth - 1);
      }
    }
    YAML::Emitter out;
    out << root;
    if (!out.good()) {
      d.error = "cannot write the site as YAML: " + out.GetLastError();
      return d;
    }
    d.text = "# Written by the p2cws site editor (comments are not preserved).\n" +
             std::string(out.c_str()) + "\n";
  } catch (const core::Error& e) {
    d.error = std::string("site JSON ") + e.what();
    return d;
  } catch (const YAML::Exception& e) {
    d.error = std::string("cannot write the site as YAML: ") + e.what();
    return d;
  }
  d.ok = true;
  return d;
}

}  // namespace p2cws::service
