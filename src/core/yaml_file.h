// YAML at the boundary: loading a config or site file and reading a map's keys, with errors
// that name the file, the line and what is wrong (docs/SITE.md, docs/SERVICE.md). yaml-cpp's
// own messages ("bad file", "bad conversion") name neither.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace p2cws::core {

// The document of `path`; `what` names the kind of file in messages ("site", "service config").
// Throws core::Error: "WHAT 'PATH': cannot read file", "... YAML error at line L, column C:
// MSG", "... nested deeper than yaml-cpp's limit at line L" (a hostile or broken file).
YAML::Node LoadYamlFile(const std::string& path, const std::string& what);

// The key of a map entry as text. A key that is a list or a map ({a: 1}: 2) throws core::Error
// "WHERE: line L: a key must be a plain name, not a list or a map".
std::string KeyText(const YAML::Node& key, const std::string& where);

}  // namespace p2cws::core
