// ISO 8601 (UTC) times of --from / --to.
#include <gtest/gtest.h>

#include "core/error.h"
#include "report/time_range.h"
#include "report_test_db.h"

namespace p2cws::report {
namespace {

using testing::kHourMs;
using testing::kJan1Ms;
constexpr int64_t kDayMs = 24 * kHourMs;

std::string ErrorOf(const std::string& text, const std::string& what) {
  try {
    ParseIso8601Utc(text, what);
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(ReportTime, ParsesTheAcceptedForms) {
  EXPECT_EQ(ParseIso8601Utc("2026-01-01", "--from"), kJan1Ms);
  EXPECT_EQ(ParseIso8601Utc("2026-01-01T08:00", "--from"), kJan1Ms + 8 * kHourMs);
  EXPECT_EQ(ParseIso8601Utc("2026-01-01T08:00:00Z", "--from"), kJan1Ms + 8 * kHourMs);
  EXPECT_EQ(ParseIso8601Utc("2026-01-01T08:00Z", "--from"), kJan1Ms + 8 * kHourMs);
  // 2026 is no leap year: Jan 31 + Feb 28 days to March 1st.
  EXPECT_EQ(ParseIso8601Utc("2026-03-01T00:00:30", "--to"), kJan1Ms + 59 * kDayMs + 30000);
  EXPECT_EQ(ParseIso8601Utc("2024-02-29", "--to"), kJan1Ms - (366 + 306) * kDayMs);
}

TEST(ReportTime, RejectsOtherFormsNamingTheOption) {
  for (const char* bad :
       {"2026-01-01T08:00+02:00", "2026-01-01T08:00:00+00:00", "01/01/2026", "2026-1-1",
        "2026-01-01 08:00", "2026-13-01", "2026-02-29", "2026-01-01T24:00", "2026-01-01T08:60",
        "2026-01-01T08", "", "now", "2026-01-01T08:00:00.5Z"}) {
    const std::string e = ErrorOf(bad, "--from");
    EXPECT_NE(e.find("--from"), std::string::npos) << bad << " -> " << e;
    EXPECT_NE(e.find(std::string("\"") + bad + "\""), std::string::npos) << e;
  }
  EXPECT_NE(ErrorOf("2026-01-01T08:00+02:00", "--to").find("UTC"), std::string::npos);
}

TEST(ReportTime, RangeIsFromIncludedToExcluded) {
  const TimeRange r = ParseTimeRange("2026-01-01", "2026-01-02");
  EXPECT_TRUE(r.Contains(kJan1Ms));
  EXPECT_TRUE(r.Contains(kJan1Ms + kDayMs - 1));
  EXPECT_FALSE(r.Contains(kJan1Ms + kDayMs));
  EXPECT_FALSE(r.Contains(kJan1Ms - 1));
  EXPECT_THROW(ParseTimeRange("2026-01-02", "2026-01-01"), core::Error);
  EXPECT_THROW(ParseTimeRange("2026-01-01", "2026-01-01"), core::Error);
  const TimeRange open = ParseTimeRange("", "");
  EXPECT_FALSE(open.has_from());
  EXPECT_FALSE(open.has_to());
}

TEST(ReportTime, HourOfDayAndFormat) {
  EXPECT_EQ(HourOfDayUtc(kJan1Ms + 8 * kHourMs + 59 * 60000), 8);
  EXPECT_EQ(HourOfDayUtc(kJan1Ms - 1), 23);  // 2025-12-31T23:59:59.999
  EXPECT_EQ(HourOfDayUtc(-1), 23);           // before 1970
  EXPECT_EQ(FormatUtc(kJan1Ms + 8 * kHourMs), "2026-01-01 08:00 UTC");
  EXPECT_EQ(FormatUtc(kJan1Ms + 8 * kHourMs + 5000), "2026-01-01 08:00:05 UTC");
}

}  // namespace
}  // namespace p2cws::report
