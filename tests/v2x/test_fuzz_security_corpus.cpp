// Replays the committed seed corpus and the regression inputs of the security fuzz targets
// (tests/v2x/fuzz/{corpus,regressions}/{certificate,secured_data}) through the entry points
// the libFuzzer targets use, with every 7th prefix and one flipped bit per 13 octets: no crash,
// no violated property (fuzz_security_entries.cpp aborts on a violation).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "fuzz/corpus_replay.h"
#include "fuzz/fuzz_security_entries.h"
#include "v2x/security/ieee1609.h"

namespace p2cws::v2x::fuzz {
namespace {

namespace fs = std::filesystem;

size_t Replay(const std::string& target, void (*entry)(const uint8_t*, size_t)) {
  return ReplayCorpus(target, entry, /*flip_bits=*/true);
}

TEST(FuzzSecurityCorpus, Certificate) {
  EXPECT_GE(Replay("certificate", FuzzCertificate), 6u);
  // The seeds are what they claim: each parses.
  for (const auto& f :
       fs::directory_iterator(fs::path(P2CWS_SOURCE_DIR) / "tests/v2x/fuzz/corpus/certificate")) {
    std::ifstream in(f.path(), std::ios::binary);
    const std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
    EXPECT_NO_THROW(sec::ParseCertificate(b)) << f.path();
  }
}
TEST(FuzzSecurityCorpus, SecuredData) { EXPECT_GE(Replay("secured_data", FuzzSecuredData), 12u); }

}  // namespace
}  // namespace p2cws::v2x::fuzz
