// JsonlWriter — one JSON object per line, flushed per frame so a crash loses at most one line.
#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace p2cws::io {

class JsonlWriter {
 public:
  // Throws core::Error naming the path when it cannot be created.
  explicit JsonlWriter(const std::string& path);
  void Write(const nlohmann::json& record);
  int64_t Lines() const { return lines_; }

 private:
  std::string path_;
  std::ofstream out_;
  int64_t lines_ = 0;
};

}  // namespace p2cws::io
