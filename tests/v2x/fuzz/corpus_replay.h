// Replays a fuzz target's committed seed corpus and regression inputs
// (tests/v2x/fuzz/{corpus,regressions}/<target>/) through its entry point: each file whole, every
// 7th prefix (truncation is the commonest defect on a radio link) and, with `flip_bits`, the file
// with one bit changed per 13 octets. Returns the number of files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace p2cws::v2x::fuzz {

inline size_t ReplayCorpus(const std::string& target, void (*entry)(const uint8_t*, size_t),
                           bool flip_bits) {
  namespace fs = std::filesystem;
  size_t n = 0;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(P2CWS_SOURCE_DIR) / "tests/v2x/fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& f : fs::directory_iterator(dir)) {
      std::ifstream in(f.path(), std::ios::binary);
      std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
      entry(bytes.data(), bytes.size());
      for (size_t len = 0; len < bytes.size(); len += 7) entry(bytes.data(), len);
      for (size_t i = 0; flip_bits && i < bytes.size(); i += 13) {
        bytes[i] ^= 0x10;
        entry(bytes.data(), bytes.size());
        bytes[i] ^= 0x10;
      }
      ++n;
    }
  }
  return n;
}

}  // namespace p2cws::v2x::fuzz
