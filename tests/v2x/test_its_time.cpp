// TimestampIts / generationDeltaTime against values computed by hand from the definition
// (TAI ms since 2004-01-01T00:00:00 UTC; leap seconds since: 2005-12-31, 2008-12-31,
// 2012-06-30, 2015-06-30, 2016-12-31) and against what Wireshark 4.0 displays.
#include <gtest/gtest.h>

#include "core/error.h"
#include "v2x/its_time.h"

namespace p2cws::v2x {
namespace {

constexpr int64_t kUs = 1000000;

TEST(ItsTime, EpochAndLeapSeconds) {
  EXPECT_EQ(TimestampItsFromUtcUs(1072915200 * kUs), 0);  // 2004-01-01T00:00:00Z
  // 2005-12-31T23:59:59Z: 63158399 s after the epoch, no leap second yet.
  EXPECT_EQ(TimestampItsFromUtcUs(1136073599 * kUs), 63158399000);
  // 2006-01-01T00:00:00Z: one UTC second later, but TAI counted the leap second 23:59:60 too.
  EXPECT_EQ(TimestampItsFromUtcUs(1136073600 * kUs), 63158401000);
  EXPECT_EQ(LeapSecondsSince2004(1136073599 * kUs), 0);
  EXPECT_EQ(LeapSecondsSince2004(1136073600 * kUs), 1);
  // 2020-01-01T00:00:00Z: (1577836800 - 1072915200) s + 5 leap seconds.
  EXPECT_EQ(TimestampItsFromUtcUs(1577836800 * kUs), 504921605000);
  // 2023-11-14T22:13:20Z: Wireshark 4.0 shows referenceTime 627084805000 as exactly this UTC
  // instant (seen in the tshark interop test's pcap), an independent check of the offset.
  EXPECT_EQ(TimestampItsFromUtcUs(1700000000 * kUs), 627084805000);
  // Milliseconds truncate, they do not round.
  EXPECT_EQ(TimestampItsFromUtcUs(1700000000 * kUs + 999), 627084805000);
  EXPECT_EQ(TimestampItsFromUtcUs(1700000000 * kUs + 1000), 627084805001);
}

TEST(ItsTime, InverseAndRange) {
  EXPECT_EQ(UtcUsFromTimestampIts(504921605000), 1577836800 * kUs);
  EXPECT_EQ(UtcUsFromTimestampIts(63158401000), 1136073600 * kUs);
  EXPECT_EQ(UtcUsFromTimestampIts(63158399000), 1136073599 * kUs);
  // The largest TimestampIts (2^42 - 1 ms, in 2143) and one millisecond past it.
  const int64_t max_utc_us = (kTimestampItsMax - 5000) * 1000 + 1072915200 * kUs;
  EXPECT_EQ(TimestampItsFromUtcUs(max_utc_us), kTimestampItsMax);
  EXPECT_EQ(UtcUsFromTimestampIts(kTimestampItsMax), max_utc_us);
  EXPECT_THROW(TimestampItsFromUtcUs(max_utc_us + 1000), core::Error);
  EXPECT_THROW(TimestampItsFromUtcUs(0), core::Error);  // 1970: an unset clock
}

TEST(ItsTime, GenerationDeltaTimeAndGnTimestamp) {
  EXPECT_EQ(GenerationDeltaTime(504921605000), 17288);  // 504921605000 mod 65536
  EXPECT_EQ(GenerationDeltaTime(627084805000), 50056);
  EXPECT_EQ(GnTimestamp(627084805000), 19579784u);  // mod 2^32
}

TEST(ItsTime, ResolveGenerationDeltaTimeAcrossTheWrap) {
  const int64_t now = 65536LL * 100 + 10;
  EXPECT_EQ(ResolveGenerationDeltaTime(10, now), now);
  EXPECT_EQ(ResolveGenerationDeltaTime(65530, now), now - 16);  // just before the wrap
  EXPECT_EQ(ResolveGenerationDeltaTime(50, now), now + 40);     // slightly ahead
  // Half a period away is the limit of what the 16-bit field can say.
  EXPECT_EQ(ResolveGenerationDeltaTime(static_cast<uint16_t>(10 + 32767), now), now + 32767);
  EXPECT_EQ(ResolveGenerationDeltaTime(static_cast<uint16_t>(10 + 32768), now), now - 32768);
}

}  // namespace
}  // namespace p2cws::v2x
