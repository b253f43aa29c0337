// libFuzzer target for the site editor's JSON -> YAML path (POST /api/site: nesting bound,
// parse, merge, emit, re-read, site validation): tests/fuzz/site_json_entry.h has the
// properties. Built with clang (tests/fuzz/CMakeLists.txt); crashes found become inputs in
// corpus/site_json/ (replayed by tests/service/test_site_json_corpus.cpp in every build).
#include <cstddef>
#include <cstdint>

#include "site_json_entry.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  p2cws::fuzz::SiteJsonOneInput(data, size);
  return 0;
}
