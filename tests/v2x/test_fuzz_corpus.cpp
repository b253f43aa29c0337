// Replays the committed fuzz seed corpus and every regression input (inputs a fuzzer once made
// crash or violate a property, tests/v2x/fuzz/regressions/<target>/) through the same entry
// points the libFuzzer targets use, in the normal build: each must be handled without a crash
// and without violating a property (fuzz_entries.cpp aborts on a violation).
#include <gtest/gtest.h>

#include "fuzz/corpus_replay.h"
#include "fuzz/fuzz_entries.h"

namespace p2cws::v2x::fuzz {
namespace {

size_t Replay(const std::string& target, void (*entry)(const uint8_t*, size_t)) {
  return ReplayCorpus(target, entry, /*flip_bits=*/false);
}

TEST(FuzzCorpus, CamDecoder) { EXPECT_GT(Replay("cam_decoder", FuzzCamDecoder), 5u); }
TEST(FuzzCorpus, GnBtp) { EXPECT_GT(Replay("gn_btp", FuzzGnBtp), 5u); }
TEST(FuzzCorpus, CamReceiver) { EXPECT_GT(Replay("cam_receiver", FuzzCamReceiver), 5u); }
TEST(FuzzCorpus, DenmCpm) { EXPECT_GT(Replay("denm_cpm", FuzzDenmCpmDecoders), 5u); }
TEST(FuzzCorpus, MapemSpatem) { EXPECT_GE(Replay("mapem_spatem", FuzzMapemSpatemDecoders), 5u); }

}  // namespace
}  // namespace p2cws::v2x::fuzz
