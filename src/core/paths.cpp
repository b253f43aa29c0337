#include "core/paths.h"

#include <sys/stat.h>

#include <cstdlib>

namespace p2cws::core {
namespace {
std::string EnvOr(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return (v && *v) ? std::string(v) : std::string(fallback);
}
}  // namespace

std::string ModelDir() { return EnvOr("P2CWS_MODEL_DIR", P2CWS_DEFAULT_MODEL_DIR); }
std::string DataDir() { return EnvOr("P2CWS_DATA_DIR", P2CWS_DEFAULT_DATA_DIR); }
std::string DemoVideo() { return EnvOr("P2CWS_DEMO_VIDEO", P2CWS_DEFAULT_DEMO_VIDEO); }

bool FileExists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

}  // namespace p2cws::core
