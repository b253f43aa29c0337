// ETSI ITS time base (TS 102 894-2, DE TimestampIts / GenerationDeltaTime) from UTC.
//
// TimestampIts counts milliseconds of TAI since 2004-01-01T00:00:00.000 UTC. TAI ran 32 s ahead
// of UTC then and runs 37 s ahead since 2017-01-01, so a TimestampIts is the UTC millisecond count
// since 2004 plus the leap seconds inserted after 2004 (five so far, table in its_time.cpp).
// GenerationDeltaTime (CAM, CPM) is TimestampIts mod 65536. The GeoNetworking position vector
// timestamp (EN 302 636-4-1 §9.5.2) is TimestampIts mod 2^32.
//
// Inputs are int64 microseconds of UTC since the Unix epoch (`utc_us`): the service's own clock
// when live, the scenario's epoch plus scenario time offline.
//
//   int64_t its = TimestampItsFromUtcUs(1577836800000000);  // 2020-01-01: 504921605000
//   uint16_t gdt = GenerationDeltaTime(its);
//
// Errors: TimestampItsFromUtcUs throws core::Error for instants before 2004 or after the
// TimestampIts range (year 2143).
#pragma once

#include <cstdint>

namespace p2cws::v2x {

constexpr int64_t kTimestampItsMax = (int64_t{1} << 42) - 1;  // DE TimestampIts upper bound
constexpr int64_t kUnixUtcSecondsAt2004 = 1072915200;         // 2004-01-01T00:00:00Z

// Whether the local clock is disciplined to UTC (GNSS / PTP / NTP in sync). Messages stamped by an
// unsynchronised clock are dropped by receivers (> ~40 ms future / > ~2 s past) or, worse,
// accepted with a wrong time: the transmitter refuses to send them (counted).
enum class ClockStatus { kSynchronised, kUnsynchronised };

// Leap seconds inserted after 2004-01-01 and before `utc_us` (0..5 with today's table).
int LeapSecondsSince2004(int64_t utc_us);
int64_t TimestampItsFromUtcUs(int64_t utc_us);
// The inverse (microsecond resolution is lost: TimestampIts has milliseconds).
int64_t UtcUsFromTimestampIts(int64_t its_ms);
inline uint16_t GenerationDeltaTime(int64_t its_ms) {
  return static_cast<uint16_t>(its_ms & 0xFFFF);
}
inline uint32_t GnTimestamp(int64_t its_ms) { return static_cast<uint32_t>(its_ms & 0xFFFFFFFF); }

// The TimestampIts a received GenerationDeltaTime stands for: the instant congruent to `gdt`
// modulo 65536 that is closest to `now_its_ms` (so up to ~32.8 s either side is unambiguous).
int64_t ResolveGenerationDeltaTime(uint16_t gdt, int64_t now_its_ms);

}  // namespace p2cws::v2x
