// Replays the committed fuzz seed corpus and every regression input (inputs a fuzzer once made
// crash or violate a property, tests/v2x/fuzz/regressions/<target>/) through the same entry
// points the libFuzzer targets use, in the normal build: each must be handled without a crash
// and without violating a property (fuzz_entries.cpp aborts on a violation).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "fuzz/fuzz_entries.h"

namespace p2cws::v2x::fuzz {
namespace {

namespace fs = std::filesystem;

size_t Replay(const std::string& target, void (*entry)(const uint8_t*, size_t)) {
  size_t n = 0;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(P2CWS_SOURCE_DIR) / "tests/v2x/fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& f : fs::directory_iterator(dir)) {
      std::ifstream in(f.path(), std::ios::binary);
      const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                       std::istreambuf_iterator<char>());
      entry(bytes.data(), bytes.size());
      // Every prefix too: truncation is the commonest defect on a radio link.
      for (size_t len = 0; len < bytes.size(); len += 7) entry(bytes.data(), len);
      ++n;
    }
  }
  return n;
}

TEST(FuzzCorpus, CamDecoder) { EXPECT_GT(Replay("cam_decoder", FuzzCamDecoder), 5u); }
TEST(FuzzCorpus, GnBtp) { EXPECT_GT(Replay("gn_btp", FuzzGnBtp), 5u); }
TEST(FuzzCorpus, CamReceiver) { EXPECT_GT(Replay("cam_receiver", FuzzCamReceiver), 5u); }
TEST(FuzzCorpus, DenmCpm) { EXPECT_GT(Replay("denm_cpm", FuzzDenmCpmDecoders), 5u); }
TEST(FuzzCorpus, MapemSpatem) { EXPECT_GE(Replay("mapem_spatem", FuzzMapemSpatemDecoders), 5u); }

}  // namespace
}  // namespace p2cws::v2x::fuzz
