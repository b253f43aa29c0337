// The time range of a report: [from, to) in UNIX milliseconds (UTC), and the ISO 8601 forms the
// command line accepts for its ends.
//
//   ParseIso8601Utc("2026-01-01T08:00:00Z", "--from") == 1767254400000
//   accepted: 2026-01-01 | 2026-01-01T08:00 | 2026-01-01T08:00:00, each optionally ending in Z;
//   UTC only (an offset such as +02:00 is rejected, so is any other form): a core::Error that
//   names the option and the text.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

namespace p2cws::report {

struct TimeRange {
  int64_t from_unix_ms = std::numeric_limits<int64_t>::min();  // inclusive
  int64_t to_unix_ms = std::numeric_limits<int64_t>::max();    // exclusive
  bool has_from() const { return from_unix_ms != std::numeric_limits<int64_t>::min(); }
  bool has_to() const { return to_unix_ms != std::numeric_limits<int64_t>::max(); }
  bool Contains(int64_t t_unix_ms) const {
    return t_unix_ms >= from_unix_ms && t_unix_ms < to_unix_ms;
  }
};

// `what` names the option in the error ("--from").
int64_t ParseIso8601Utc(const std::string& text, const std::string& what);

// Both ends parsed (empty text: unbounded); throws when from >= to.
TimeRange ParseTimeRange(const std::string& from, const std::string& to);

// "2026-01-01 08:00:00 UTC" (seconds shown only when not zero).
std::string FormatUtc(int64_t t_unix_ms);

// Hour of day (0-23, UTC) of a UNIX time, negative times included.
int HourOfDayUtc(int64_t t_unix_ms);

}  // namespace p2cws::report
