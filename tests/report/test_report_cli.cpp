// `p2cws report` as a user runs it: the page and its summary line, exit 2 on bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "report_test_db.h"

namespace p2cws::testing {
namespace {

void TwoDatabases(const std::string& dir) {
  TestDb a(dir + "/a.sqlite");
  TestDb b(dir + "/b.sqlite");
  for (int i = 0; i < 3; ++i) {
    TestConflict c;
    c.conflict_id = i + 1;
    c.start_unix_ms = kJan1Ms + (8 + i) * kHourMs;
    c.max_level = i == 0 ? "imminent" : "advisory";
    a.AddConflict(c);
    c.rsu_id = "rsu-b";
    if (i < 2) b.AddConflict(c);
  }
  TestConflict next_day;
  next_day.conflict_id = 99;
  next_day.start_unix_ms = kJan1Ms + 24 * kHourMs;  // == --to: excluded
  a.AddConflict(next_day);
}

TEST(ReportCli, WritesThePageOfTwoDatabases) {
  P2CWS_REQUIRE_BINARY();
  const std::string dir = TestDir("cli");
  TwoDatabases(dir);
  const CliResult r = RunP2cws("report --db " + dir + "/a.sqlite --db " + dir + "/b.sqlite --out " +
                               dir + "/out --from 2026-01-01 --to 2026-01-02T00:00:00Z");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find(dir + "/out/report.html: 5 conflicts (3 advisory, 0 warning, 2 imminent)"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/report.html"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/pet_histogram.svg"));
}

TEST(ReportCli, BadInputExitsTwoNamingIt) {
  P2CWS_REQUIRE_BINARY();
  const std::string dir = TestDir("clibad");
  TwoDatabases(dir);
  std::ofstream(dir + "/text.sqlite") << "not a database at all, just some text in a file\n";
  CliResult r = RunP2cws("report --db " + dir + "/text.sqlite --out " + dir + "/out", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find(dir + "/text.sqlite: not an SQLite database"), std::string::npos) << r.out;

  r = RunP2cws("report --db " + dir + "/a.sqlite --out " + dir + "/out --from 2026/01/01", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--from: \"2026/01/01\""), std::string::npos) << r.out;

  // Nothing listens on port 1: the error names the option and hides the password.
  r = RunP2cws("report --postgres postgresql://u:pw@127.0.0.1:1/conflicts --out " + dir + "/out",
               true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--postgres postgresql://u:***@127.0.0.1:1/conflicts: cannot connect"),
            std::string::npos)
      << r.out;

  r = RunP2cws("report --out " + dir + "/out", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--db"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace p2cws::testing
