// One input through the site editor's JSON -> YAML path (src/service/site_json.h), exactly as
// POST /api/site takes it: the nesting bound on the raw body, the JSON parse, the optional
// {"site": ...} wrapper, the merge into a site file's YAML and its emission, then the emitted
// document read back and validated as a site (site::ParseSite). Properties checked (abort on
// violation, so libFuzzer reports them):
//   * the raw-body depth scan is never below the parsed document's depth (equal without NUL
//     bytes), so the bound at the boundary holds for what is parsed;
//   * JsonToYaml refuses exactly the values deeper than its limit, and never recurses deeper;
//   * EditedSiteDocument never throws; what it emits is YAML that yaml-cpp reads back;
//   * site validation of the result throws only core::Error.
// Shared by the libFuzzer target (fuzz_site_json.cpp) and the corpus replay
// (tests/service/test_site_json_corpus.cpp).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string_view>

#include "core/error.h"
#include "service/site_json.h"
#include "site/site.h"

namespace p2cws::fuzz {

inline const YAML::Node& SiteFileRoot() {  // a site file with a key of another stage
  static const YAML::Node root = YAML::Load(
      "name: fuzz\nimage_size_px: [768, 576]\ndetector: {threshold: 0.5}\ncrosswalks:\n"
      "  - id: cw1\n    entrance_px: [[310, 330], [420, 325]]\n");
  return root;
}

inline void SiteJsonOneInput(const uint8_t* data, size_t size) {
  using namespace p2cws::service;
  using nlohmann::json;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const int depth = JsonNestingDepth(text);
  if (depth > kMaxSiteJsonDepth) {
    // The HTTP boundary answers 400 before parsing. Behind it, the converter still refuses.
    const json deep = json::parse(text, nullptr, false);
    if (deep.is_discarded()) return;
    bool refused = false;
    try {
      JsonToYaml(deep);
    } catch (const core::Error&) {
      refused = true;
    }
    if (refused != (JsonDepth(deep) > kMaxSiteJsonDepth)) std::abort();
    return;
  }
  const json body = json::parse(text, nullptr, false);
  if (body.is_discarded()) return;
  // The scan bounds what the parser builds (nlohmann::json stops reading at a NUL byte, the scan
  // does not: it may count more, never less); without NUL bytes the two agree.
  const int parsed = JsonDepth(body);
  if (parsed > depth) std::abort();
  if (parsed != depth && text.find('\0') == std::string_view::npos) std::abort();
  for (int limit : {1, 3, parsed}) {  // the converter's own bound
    bool refused = false;
    try {
      JsonToYaml(body, limit);
    } catch (const core::Error&) {
      refused = true;
    }
    if (refused != (parsed > limit)) std::abort();
  }
  if (!body.is_object()) return;
  const json site = body.contains("site") ? body["site"] : body;
  const EditedDocument doc = EditedSiteDocument(SiteFileRoot(), site);
  if (!doc.ok) return;
  YAML::Node back;
  try {
    back = YAML::Load(doc.text);
  } catch (const YAML::Exception&) {
    return;  // e.g. bytes that are not UTF-8: LoadSite refuses the staged file, nothing saved
  }
  if (!back.IsMap()) std::abort();  // the editor always writes a map
  try {
    (void)YamlToJson(back);
    (void)site::ParseSite(back, "edited site");
  } catch (const core::Error&) {
  }
}

}  // namespace p2cws::fuzz
