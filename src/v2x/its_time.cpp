#include "v2x/its_time.h"

#include <string>

#include "core/error.h"

namespace p2cws::v2x {

namespace {

// UTC instants (Unix seconds) from which one more leap second has been inserted since 2004
// (IERS Bulletin C): 2005-12-31, 2008-12-31, 2012-06-30, 2015-06-30, 2016-12-31. None is
// announced after 2016; a new one would be appended here.
constexpr int64_t kLeapSecondStarts[] = {
    1136073600,  // 2006-01-01
    1230768000,  // 2009-01-01
    1341100800,  // 2012-07-01
    1435708800,  // 2015-07-01
    1483228800,  // 2017-01-01
};

constexpr int64_t kUsPerS = 1000000;

int64_t FloorDiv(int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }

}  // namespace

int LeapSecondsSince2004(int64_t utc_us) {
  int n = 0;
  for (int64_t start : kLeapSecondStarts) {
    if (utc_us >= start * kUsPerS) ++n;
  }
  return n;
}

int64_t TimestampItsFromUtcUs(int64_t utc_us) {
  const int64_t since_2004_ms = FloorDiv(utc_us - kUnixUtcSecondsAt2004 * kUsPerS, 1000);
  if (since_2004_ms < 0) {
    throw core::Error("TimestampIts: UTC time " + std::to_string(utc_us) +
                      " us is before 2004-01-01 (is the clock set?)");
  }
  const int64_t its = since_2004_ms + 1000 * LeapSecondsSince2004(utc_us);
  if (its > kTimestampItsMax) {
    throw core::Error("TimestampIts: UTC time " + std::to_string(utc_us) +
                      " us is past the TimestampIts range");
  }
  return its;
}

int64_t UtcUsFromTimestampIts(int64_t its_ms) {
  // Subtract the leap seconds in force at that TAI instant: walk the table in TAI terms.
  int leaps = 0;
  for (int64_t start : kLeapSecondStarts) {
    const int64_t start_its_ms = (start - kUnixUtcSecondsAt2004) * 1000 + 1000 * (leaps + 1);
    if (its_ms >= start_its_ms) ++leaps;
  }
  return (its_ms - 1000 * leaps) * 1000 + kUnixUtcSecondsAt2004 * kUsPerS;
}

int64_t ResolveGenerationDeltaTime(uint16_t gdt, int64_t now_its_ms) {
  // Difference (gdt - now) mod 65536 mapped to [-32768, 32767].
  const int64_t now_mod = now_its_ms & 0xFFFF;
  int64_t d = static_cast<int64_t>(gdt) - now_mod;
  if (d > 32767) d -= 65536;
  if (d < -32768) d += 65536;
  return now_its_ms + d;
}

}  // namespace p2cws::v2x
