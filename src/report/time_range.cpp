#include "report/time_range.h"

#include <cstdio>
#include <ctime>

#include "core/error.h"

namespace p2cws::report {
namespace {

constexpr int64_t kMsPerSecond = 1000;
constexpr int64_t kMsPerHour = 3600 * kMsPerSecond;
constexpr int64_t kMsPerDay = 24 * kMsPerHour;

bool IsLeap(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

int DaysInMonth(int y, int m) {
  static const int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return m == 2 && IsLeap(y) ? 29 : kDays[m - 1];
}

// Digits at text[pos, pos + n) as a number; -1 when one is not a digit or the text is short.
int Digits(const std::string& text, size_t pos, size_t n) {
  if (pos + n > text.size()) return -1;
  int v = 0;
  for (size_t i = pos; i < pos + n; ++i) {
    if (text[i] < '0' || text[i] > '9') return -1;
    v = v * 10 + (text[i] - '0');
  }
  return v;
}

}  // namespace

int64_t ParseIso8601Utc(const std::string& text, const std::string& what) {
  const auto bad = [&](const std::string& why) {
    return core::Error(what + ": \"" + text + "\": " + why +
                       " (expected an ISO 8601 UTC time: 2026-01-01, 2026-01-01T08:00, "
                       "2026-01-01T08:00:00, optionally ending in Z)");
  };
  std::string s = text;
  if (!s.empty() && (s.back() == 'Z' || s.back() == 'z') && s.size() > 10) s.pop_back();
  // The forms by length: 10 date, 16 date+HH:MM, 19 date+HH:MM:SS.
  if (s.size() != 10 && s.size() != 16 && s.size() != 19) {
    if (s.size() > 19 && (s[19] == '+' || s[19] == '-')) {
      throw bad("only UTC times are accepted (end in Z or give no offset)");
    }
    if (s.size() == 22 && (s[16] == '+' || s[16] == '-')) {
      throw bad("only UTC times are accepted (end in Z or give no offset)");
    }
    throw bad("not one of the accepted forms");
  }
  const int year = Digits(s, 0, 4), month = Digits(s, 5, 2), day = Digits(s, 8, 2);
  if (year < 0 || month < 0 || day < 0 || s[4] != '-' || s[7] != '-') {
    throw bad("not a date YYYY-MM-DD");
  }
  if (month < 1 || month > 12) throw bad("month out of range");
  if (day < 1 || day > DaysInMonth(year, month)) throw bad("day out of range");
  int hour = 0, minute = 0, second = 0;
  if (s.size() >= 16) {
    if (s[10] != 'T' && s[10] != 't') throw bad("the time must follow a T");
    hour = Digits(s, 11, 2);
    minute = Digits(s, 14, 2);
    if (hour < 0 || minute < 0 || s[13] != ':') throw bad("not a time HH:MM");
    if (s.size() == 19) {
      second = Digits(s, 17, 2);
      if (second < 0 || s[16] != ':') throw bad("not a time HH:MM:SS");
    }
    if (hour > 23 || minute > 59 || second > 59) throw bad("time out of range");
  }
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = second;
  return static_cast<int64_t>(timegm(&tm)) * kMsPerSecond;
}

TimeRange ParseTimeRange(const std::string& from, const std::string& to) {
  TimeRange r;
  if (!from.empty()) r.from_unix_ms = ParseIso8601Utc(from, "--from");
  if (!to.empty()) r.to_unix_ms = ParseIso8601Utc(to, "--to");
  if (r.from_unix_ms >= r.to_unix_ms) {
    throw core::Error("--from " + from + " is not before --to " + to +
                      " (the range is [from, to))");
  }
  return r;
}

std::string FormatUtc(int64_t t_unix_ms) {
  int64_t s = t_unix_ms / kMsPerSecond;
  if (t_unix_ms % kMsPerSecond < 0) --s;
  const std::time_t t = static_cast<std::time_t>(s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, tm.tm_sec != 0 ? "%Y-%m-%d %H:%M:%S UTC" : "%Y-%m-%d %H:%M UTC",
                &tm);
  return buf;
}

int HourOfDayUtc(int64_t t_unix_ms) {
  int64_t in_day = t_unix_ms % kMsPerDay;
  if (in_day < 0) in_day += kMsPerDay;
  return static_cast<int>(in_day / kMsPerHour);
}

}  // namespace p2cws::report
