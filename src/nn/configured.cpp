#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <fstream>

#include "core/error.h"
#include "nn/model.h"

// Backend choice from configuration and the models manifest (kept apart from model.cpp so that
// tools/check_onnx.cpp can build the backends without yaml-cpp and spdlog).
namespace p2cws::nn {

std::string ManifestPath() {
  const char* v = std::getenv("P2CWS_MANIFEST");
  return v && *v ? v : P2CWS_DEFAULT_MANIFEST;
}

std::string ManifestBackend(const std::string& onnx_path) {
  const std::string path = ManifestPath();
  if (!std::ifstream(path)) return "";
  const std::string file = onnx_path.substr(onnx_path.find_last_of('/') + 1);
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw core::Error(path + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  for (const auto& m : doc["models"]) {
    if (!m["onnx"] || m["onnx"].as<std::string>() != file) continue;
    if (!m["backend"]) return "";
    std::string b = m["backend"].as<std::string>();
    ParseBackend(b, path + ": model '" + m["name"].as<std::string>("?") + "'.backend");
    return b;
  }
  return "";
}

std::unique_ptr<Model> LoadConfigured(const std::string& onnx_path, const std::string& backend,
                                      ModelOptions options, const std::string& where) {
  if (backend != "auto") {
    options.backend = ParseBackend(backend, where);
    return Model::Load(onnx_path, options);
  }
  const std::string listed = ManifestBackend(onnx_path);
  if (!listed.empty()) {
    options.backend = ParseBackend(listed, ManifestPath());
    return Model::Load(onnx_path, options);
  }
  options.backend = Backend::kXnnpack;
  try {
    return Model::Load(onnx_path, options);
  } catch (const core::Error& e) {
    spdlog::info("{}: backend auto: xnnpack cannot run '{}' ({}); using opencv", where, onnx_path,
                 e.what());
  }
  options.backend = Backend::kOpenCv;
  return Model::Load(onnx_path, options);
}

}  // namespace p2cws::nn
