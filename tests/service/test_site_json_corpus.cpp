// Replays the committed corpus of the site editor's fuzz target (tests/fuzz/corpus/site_json,
// including the 10 000-level body that crashed the service) through the same entry point, in
// the normal build (no clang needed): every input runs to the end without a crash or abort.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "site_json_entry.h"

namespace {

TEST(SiteJsonCorpus, EveryInputRuns) {
  const std::string dir = std::string(P2CWS_SOURCE_DIR) + "/tests/fuzz/corpus/site_json";
  int n = 0;
  bool deep = false;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::ifstream f(e.path(), std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    const std::string bytes = s.str();
    p2cws::fuzz::SiteJsonOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    deep = deep || p2cws::service::JsonNestingDepth(bytes) > p2cws::service::kMaxSiteJsonDepth;
    ++n;
  }
  EXPECT_GE(n, 8) << dir;
  EXPECT_TRUE(deep) << "the corpus keeps a body deeper than the bound";
}

}  // namespace
