// The SQLite loader: every column, the [from, to) filter, merging, and bad files.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "report/load.h"
#include "report/report.h"
#include "report_test_db.h"

namespace p2cws::report {
namespace {

using testing::kHourMs;
using testing::kJan1Ms;
using testing::TestConflict;
using testing::TestDb;
using testing::TestDir;
constexpr int64_t kBucketMs = 900000;

std::string LoadError(const std::string& path) {
  try {
    LoadSqlite(path, TimeRange{});
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(ReportLoad, ReadsEveryColumn) {
  const std::string dir = TestDir("columns");
  {
    TestDb db(dir + "/a.sqlite");
    TestConflict c;
    c.conflict_id = 42;
    c.crosswalk_id = std::nullopt;
    c.pet_s = std::nullopt;
    c.clip = "clips/42.mp4";
    db.AddConflict(c);
    db.AddCount("rsu-a", kJan1Ms, "", 12, 30);
    db.AddCamera("rsu-a", "main", 800, 600, {1, 2, 3}, std::nullopt, "{}");
  }
  const ConflictData d = LoadSqlite(dir + "/a.sqlite", TimeRange{});
  ASSERT_EQ(d.conflicts.size(), 1u);
  const ConflictRow& r = d.conflicts[0];
  EXPECT_EQ(r.rsu_id, "rsu-a");
  EXPECT_EQ(r.conflict_id, 42);
  EXPECT_FALSE(r.crosswalk_id.has_value());
  EXPECT_EQ(r.lane_id.value_or(""), "lane1");
  EXPECT_EQ(r.pedestrian_id, 7);
  EXPECT_EQ(r.vehicle_id, 9);
  EXPECT_EQ(r.vehicle_source, "camera");
  EXPECT_EQ(r.vehicle_class, "car");
  EXPECT_EQ(r.end_unix_ms, kJan1Ms + 3000);
  EXPECT_EQ(r.max_level, "warning");
  EXPECT_DOUBLE_EQ(r.min_ttc_s.value_or(-1), 2.0);
  EXPECT_FALSE(r.pet_s.has_value());
  EXPECT_DOUBLE_EQ(r.vehicle_speed_mps.value_or(-1), 11.1);
  EXPECT_DOUBLE_EQ(r.pedestrian_speed_mps.value_or(-1), 1.4);
  EXPECT_DOUBLE_EQ(r.p_cross_max.value_or(-1), 0.9);
  EXPECT_DOUBLE_EQ(r.point_x_m.value_or(-1), 5.0);
  EXPECT_EQ(r.clip.value_or(""), "clips/42.mp4");
  EXPECT_EQ(r.source, dir + "/a.sqlite");
  ASSERT_EQ(d.counts.size(), 1u);
  EXPECT_EQ(d.counts[0].pedestrians, 12);
  EXPECT_EQ(d.counts[0].vehicles, 30);
  EXPECT_EQ(d.counts[0].crosswalk_id, "");
  ASSERT_EQ(d.cameras.size(), 1u);
  EXPECT_EQ(d.cameras[0].image_jpeg, (std::vector<unsigned char>{1, 2, 3}));
  EXPECT_FALSE(d.cameras[0].px_to_m.has_value());
  EXPECT_EQ(d.cameras[0].width_px, 800);
}

TEST(ReportLoad, FromIsIncludedToIsExcluded) {
  const std::string dir = TestDir("range");
  const int64_t from = kJan1Ms + 8 * kHourMs, to = kJan1Ms + 9 * kHourMs;
  {
    TestDb db(dir + "/a.sqlite");
    const int64_t starts[] = {from - 1, from, to - 1, to};
    for (int i = 0; i < 4; ++i) {
      TestConflict c;
      c.conflict_id = i + 1;
      c.start_unix_ms = starts[i];
      db.AddConflict(c);
    }
    for (int64_t b : {from - kBucketMs, from, to - kBucketMs, to})
      db.AddCount("rsu-a", b, "", 1, 1);
  }
  const TimeRange range = ParseTimeRange("2026-01-01T08:00Z", "2026-01-01T09:00Z");
  const ConflictData d = LoadSqlite(dir + "/a.sqlite", range);
  ASSERT_EQ(d.conflicts.size(), 2u);
  EXPECT_EQ(d.conflicts[0].conflict_id, 2);  // at from
  EXPECT_EQ(d.conflicts[1].conflict_id, 3);  // 1 ms before to
  ASSERT_EQ(d.counts.size(), 2u);
  EXPECT_EQ(d.counts[0].bucket_unix_ms, from);
  EXPECT_EQ(d.counts[1].bucket_unix_ms, to - kBucketMs);
}

TEST(ReportLoad, MergesTwoDatabasesAndCountsADuplicateOnce) {
  const std::string dir = TestDir("merge");
  {
    TestDb a(dir + "/a.sqlite");
    for (int i = 0; i < 3; ++i) {
      TestConflict c;
      c.conflict_id = i + 1;
      c.start_unix_ms = kJan1Ms + i * 2000;
      a.AddConflict(c);
    }
    a.AddCount("rsu-a", kJan1Ms, "", 5, 6);
    TestDb b(dir + "/b.sqlite");
    for (int i = 0; i < 2; ++i) {
      TestConflict c;
      c.rsu_id = "rsu-b";
      c.conflict_id = i + 1;  // the same ids as rsu-a's: another unit
      c.start_unix_ms = kJan1Ms + 1000 + i * 2000;
      b.AddConflict(c);
    }
    b.AddCount("rsu-b", kJan1Ms, "", 7, 8);
  }
  ConflictData d;
  Merge(d, LoadSqlite(dir + "/a.sqlite", TimeRange{}));
  Merge(d, LoadSqlite(dir + "/b.sqlite", TimeRange{}));
  ASSERT_EQ(d.conflicts.size(), 5u);
  EXPECT_EQ(d.duplicates_dropped, 0);
  // In start order, the two units interleaved.
  const char* rsus[] = {"rsu-a", "rsu-b", "rsu-a", "rsu-b", "rsu-a"};
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(d.conflicts[i].rsu_id, rsus[i]) << i;
  EXPECT_EQ(d.counts.size(), 2u);
  EXPECT_EQ(d.sources.size(), 2u);

  Merge(d, LoadSqlite(dir + "/a.sqlite", TimeRange{}));  // the same file again
  EXPECT_EQ(d.conflicts.size(), 5u);
  EXPECT_EQ(d.counts.size(), 2u);
  EXPECT_EQ(d.duplicates_dropped, 4);  // 3 conflicts + 1 count row
}

TEST(ReportLoad, NotAnSqliteFileNamesIt) {
  const std::string path = TestDir("notsqlite") + "/notes.sqlite";
  std::ofstream(path) << "this is a text file, not a database, long enough to have a header\n";
  const std::string e = LoadError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("not an SQLite database"), std::string::npos) << e;
}

TEST(ReportLoad, MissingFileNamesIt) {
  const std::string path = TestDir("missing") + "/nothing.sqlite";
  const std::string e = LoadError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_FALSE(std::filesystem::exists(path));  // read-only: never created
}

TEST(ReportLoad, SchemaVersion2IsRejected) {
  const std::string path = TestDir("v2") + "/a.sqlite";
  {
    TestDb db(path);
    db.Exec("INSERT INTO schema_version VALUES (2, 1)");  // a later migration
  }
  const std::string e = LoadError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("schema version 2"), std::string::npos) << e;
  EXPECT_NE(e.find("reads version 1"), std::string::npos) << e;
}

TEST(ReportLoad, MissingTableIsNamed) {
  const std::string path = TestDir("notable") + "/a.sqlite";
  {
    TestDb db(path);
    db.Exec("DROP TABLE counts_15min");
  }
  const std::string e = LoadError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("counts_15min"), std::string::npos) << e;

  const std::string other = TestDir("notable2") + "/other.sqlite";
  {
    TestDb db(other);
    db.Exec("DROP TABLE schema_version");
  }
  const std::string e2 = LoadError(other);
  EXPECT_NE(e2.find(other), std::string::npos) << e2;
  EXPECT_NE(e2.find("no table schema_version"), std::string::npos) << e2;
}

// The PostgreSQL loader itself is tested against a real server in tests/collect; here: a server
// that is not there is an error naming the option, the password hidden.
TEST(ReportLoad, AnUnreachablePostgresIsAnErrorNamingIt) {
  ReportOptions o;
  o.postgres_uri = "postgresql://rsu:secret@127.0.0.1:1/conflicts";
  o.out_dir = TestDir("pg");
  try {
    WriteReport(o);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--postgres postgresql://rsu:***@127.0.0.1:1/conflicts"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("secret"), std::string::npos) << e.what();
  }
}

// docs/ANALYTICS.md quotes the queries the loader runs (whitespace aside).
TEST(ReportLoad, DocsQuoteTheQueries) {
  std::ifstream f(std::string(P2CWS_SOURCE_DIR) + "/docs/ANALYTICS.md");
  std::stringstream ss;
  ss << f.rdbuf();
  const auto squash = [](const std::string& s) {
    return std::regex_replace(s, std::regex("\\s+"), " ");
  };
  const std::string doc = squash(ss.str());
  for (const char* q : {kSchemaVersionQuery, kConflictsQuery, kCountsQuery, kCamerasQuery}) {
    EXPECT_NE(doc.find(squash(q)), std::string::npos) << "docs/ANALYTICS.md lacks: " << q;
  }
}

}  // namespace
}  // namespace p2cws::report
