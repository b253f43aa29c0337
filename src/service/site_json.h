// The site editor's JSON <-> YAML conversions (service/site_edit.h) and the nesting bound of the
// JSON it accepts over HTTP (docs/SERVICE.md, "Dashboard"). Kept free of files and HTTP so that
// the libFuzzer target tests/fuzz/fuzz_site_json.cpp runs exactly this code.
//
// Contract
//   Inputs : request bodies (any bytes) for JsonNestingDepth; parsed JSON for JsonToYaml and
//            EditedSiteDocument; a site file's YAML for YamlToJson.
//   Outputs: the nesting depth; YAML nodes / the edited document's text.
//   Errors : JsonToYaml and YamlToJson throw core::Error for nesting deeper than their limit
//            (never recurse without a bound: a 10 000-level array must not exhaust the stack);
//            EditedSiteDocument never throws (the result carries the error).
#pragma once

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace p2cws::service {

// The deepest nesting the editor accepts: a site needs 4 (regions[i].polygon_px[j][u]).
inline constexpr int kMaxSiteJsonDepth = 64;

// The deepest nesting of arrays and objects in `text`, counting brackets outside JSON strings
// (RFC 8259 §7: backslash escapes). Stops at `limit` + 1, so the scan is O(size) with no
// allocation; works on any bytes (invalid JSON gets a bound too).
int JsonNestingDepth(std::string_view text, int limit = kMaxSiteJsonDepth);

// Nesting depth of parsed JSON, stopping at `limit` + 1 (scalars: 0).
int JsonDepth(const nlohmann::json& j, int limit = kMaxSiteJsonDepth);

// The site keys the editor reads and writes.
const std::vector<std::string>& EditableSiteKeys();

// YAML (a site file) as JSON: unquoted scalars that read as numbers / bools become those.
nlohmann::json YamlToJson(const YAML::Node& n, int max_depth = kMaxSiteJsonDepth);
// JSON as YAML: arrays of scalars in flow style ([u, v]), numbers with 10 significant digits.
YAML::Node JsonToYaml(const nlohmann::json& j, int max_depth = kMaxSiteJsonDepth);

struct EditedDocument {
  bool ok = false;
  std::string error;  // when !ok
  std::string text;   // the whole file: a comment line, then the YAML
};
// The site file `root` (a map; null: a new file) with the editor's keys of `site` applied: a
// key with null or [] is removed, any other value replaces the file's; other keys are kept.
EditedDocument EditedSiteDocument(const YAML::Node& root, const nlohmann::json& site);

}  // namespace p2cws::service
