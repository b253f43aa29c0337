#include "core/yaml_file.h"

#include <yaml-cpp/depthguard.h>

#include "core/error.h"

namespace p2cws::core {

YAML::Node LoadYamlFile(const std::string& path, const std::string& what) {
  const std::string name = what + " '" + path + "'";
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw Error(name + ": cannot read file");
  } catch (const YAML::DeepRecursion& e) {
    throw Error(name + ": nested deeper than " + std::to_string(e.depth() - 1) +
                " levels at line " + std::to_string(e.mark.line + 1));
  } catch (const YAML::ParserException& e) {
    throw Error(name + ": YAML error at line " + std::to_string(e.mark.line + 1) + ", column " +
                std::to_string(e.mark.column + 1) + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(name + ": " + e.what());
  }
}

std::string KeyText(const YAML::Node& key, const std::string& where) {
  if (!key.IsScalar())
    throw Error(where + ": line " + std::to_string(key.Mark().line + 1) +
                ": a key must be a plain name, not a list or a map");
  return key.Scalar();
}

}  // namespace p2cws::core
