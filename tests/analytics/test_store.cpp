// ConflictStore: the schema of docs/ANALYTICS.md read back with plain SQL, migrations and
// versions, values that must not hurt (NaN, a 1 MB string, SQL metacharacters), retention by age
// and by size, a full queue, and a kill mid-run (WAL: what was committed survives).
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include "analytics/conflict_store.h"
#include "core/error.h"

namespace p2cws::analytics {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/analytics-" + std::to_string(getpid());
  fs::create_directories(dir);
  std::string p = dir + "/" + name;
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(p + s);
  return p;
}

// One query's rows as text (NULL as "NULL"), columns joined by '|'.
std::vector<std::string> Query(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  std::vector<std::string> rows;
  while (s != nullptr && sqlite3_step(s) == SQLITE_ROW) {
    std::string row;
    for (int i = 0; i < sqlite3_column_count(s); ++i) {
      if (i) row += "|";
      const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(s, i));
      row += t != nullptr ? t : "NULL";
    }
    rows.push_back(row);
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return rows;
}

FinishedConflict Conflict(uint64_t id, int64_t start_ms, int samples = 2) {
  FinishedConflict f;
  ConflictRecord& r = f.record;
  r.rsu_id = "rsu-1";
  r.camera = "main";
  r.conflict_id = id;
  r.crosswalk_id = "cw-1";
  r.maneuver = "straight";
  r.pedestrian_id = 3;
  r.vehicle_id = 11;
  r.vehicle_class = "car";
  r.start_unix_ms = start_ms;
  r.end_unix_ms = start_ms + 2500;
  r.max_level = core::Level::kWarning;
  r.min_ttc_s = 1.25;
  r.pet_s = 0.5;
  r.vehicle_speed_mps = 13.9;
  r.point_x_m = 1.5;
  r.point_y_m = -2;
  for (int i = 0; i < samples; ++i) {
    ConflictSample s;
    s.t_unix_ms = start_ms + 100 * i;
    s.level = core::Level::kAdvisory;
    s.ttc_s = 3.0 - 0.1 * i;
    f.samples.push_back(s);
  }
  return f;
}

TEST(ConflictStore, WritesTheDocumentedSchemaAndReadsBack) {
  const std::string path = TempPath("a.sqlite");
  {
    StoreOptions o;
    o.path = path;
    auto store = ConflictStore::Open(o);
    EXPECT_TRUE(store->Put(Conflict(1, 1767225600000)));
    CountRow c{"rsu-1", "main", 1767225600000, "", 12, 3, 2};
    EXPECT_TRUE(store->Put(std::vector<CountRow>{c}));
    store->Close();
    EXPECT_EQ(store->Stats().conflicts_written, 1);
    EXPECT_EQ(store->Stats().samples_written, 2);
  }
  EXPECT_EQ(ConflictStore::SchemaVersionOf(path), kSchemaVersion);
  EXPECT_EQ(Query(path, "SELECT version FROM schema_version"), std::vector<std::string>{"1"});
  EXPECT_EQ(Query(path, "PRAGMA journal_mode"), std::vector<std::string>{"wal"});
  EXPECT_EQ(Query(path,
                  "SELECT rsu_id, conflict_id, camera, crosswalk_id, lane_id, maneuver, "
                  "vehicle_source, vehicle_class, start_unix_ms, end_unix_ms, max_level, "
                  "min_ttc_s, pet_s, vehicle_speed_mps, p_cross_max, point_x_m, point_y_m, clip "
                  "FROM conflicts"),
            std::vector<std::string>{"rsu-1|1|main|cw-1|NULL|straight|camera|car|1767225600000|"
                                     "1767225602500|warning|1.25|0.5|13.9|NULL|1.5|-2.0|NULL"});
  EXPECT_EQ(Query(path, "SELECT t_unix_ms, level, ttc_s FROM conflict_samples ORDER BY 1"),
            (std::vector<std::string>{"1767225600000|advisory|3.0", "1767225600100|advisory|2.9"}));
  EXPECT_EQ(Query(path, "SELECT * FROM counts_15min"),
            std::vector<std::string>{"rsu-1|main|1767225600000||12|3|2"});

  // Opened again: no second migration, the id continues, a restart within the interval adds
  // to its counts, and the same conflict written again replaces its row and samples.
  StoreOptions o;
  o.path = path;
  auto store = ConflictStore::Open(o);
  EXPECT_EQ(store->MaxConflictId("rsu-1"), 1u);
  EXPECT_EQ(store->MaxConflictId("rsu-2"), 0u);
  store->Put(Conflict(1, 1767225600000, 5));
  store->Put(std::vector<CountRow>{{"rsu-1", "main", 1767225600000, "", 4, 1, 0}});
  store->Close();
  EXPECT_EQ(Query(path, "SELECT count(*) FROM schema_version"), std::vector<std::string>{"1"});
  EXPECT_EQ(Query(path, "SELECT count(*) FROM conflicts"), std::vector<std::string>{"1"});
  EXPECT_EQ(Query(path, "SELECT count(*) FROM conflict_samples"), std::vector<std::string>{"5"});
  EXPECT_EQ(Query(path, "SELECT pedestrians, vehicles, crossings FROM counts_15min"),
            std::vector<std::string>{"16|4|2"});
}

TEST(ConflictStore, HostileValuesAreBoundNeverSpliced) {
  const std::string path = TempPath("hostile.sqlite");
  StoreOptions o;
  o.path = path;
  auto store = ConflictStore::Open(o);
  FinishedConflict f = Conflict(2, 1767225600000);
  f.record.rsu_id = "r'); DROP TABLE conflicts; --";
  f.record.crosswalk_id = std::string(1 << 20, 'x');      // 1 MB
  f.record.lane_id = std::string(255, 'a') + "\xc3\xa9";  // a 2-byte character across the cut
  f.record.min_ttc_s = std::nan("");
  f.record.pet_s = std::numeric_limits<double>::infinity();
  f.samples[0].ttc_s = -std::numeric_limits<double>::infinity();
  ASSERT_TRUE(store->Put(f));
  store->Close();
  const StoreStats s = store->Stats();
  EXPECT_EQ(s.conflicts_written, 1);
  EXPECT_EQ(s.write_errors, 0);
  EXPECT_EQ(s.texts_cut, 2);
  EXPECT_EQ(s.non_finite_to_null, 3);
  EXPECT_EQ(Query(path,
                  "SELECT rsu_id, length(crosswalk_id), length(CAST(lane_id AS BLOB)), "
                  "min_ttc_s, pet_s FROM conflicts"),
            std::vector<std::string>{"r'); DROP TABLE conflicts; --|256|255|NULL|NULL"});
  EXPECT_EQ(Query(path, "SELECT ttc_s FROM conflict_samples ORDER BY t_unix_ms LIMIT 1"),
            std::vector<std::string>{"NULL"});
}

TEST(ConflictStore, BadFilesAreNamed) {
  const std::string text = TempPath("not-sqlite.sqlite");
  std::ofstream(text) << "this is not a database, it is a text file of some length\n"
                      << std::string(600, 'z');
  StoreOptions o;
  o.path = text;
  try {
    ConflictStore::Open(o);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
  // A newer schema than this build's: refused, not migrated down.
  const std::string newer = TempPath("newer.sqlite");
  {
    StoreOptions n;
    n.path = newer;
    ConflictStore::Open(n)->Close();
  }
  sqlite3* db = nullptr;
  sqlite3_open(newer.c_str(), &db);
  sqlite3_exec(db, "INSERT INTO schema_version VALUES (2, 0)", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  o.path = newer;
  try {
    ConflictStore::Open(o);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(newer), std::string::npos) << m;
    EXPECT_NE(m.find("schema version 2"), std::string::npos) << m;
  }
  // A folder that cannot be created.
  o.path = "/proc/no/such/dir/c.sqlite";
  EXPECT_THROW(ConflictStore::Open(o), core::Error);
}

// The clips' size cap deleted a file: its row (that unit, that id) keeps everything but `clip`.
TEST(ConflictStore, ClearClipNullsOnlyThatRowsClip) {
  const std::string path = TempPath("clear_clip.sqlite");
  StoreOptions o;
  o.path = path;
  auto store = ConflictStore::Open(o);
  for (uint64_t id : {1, 2}) {
    FinishedConflict c = Conflict(id, 1767225600000 + 10000 * static_cast<int64_t>(id));
    c.record.clip = "clips/rsu-1-" + std::to_string(id) + ".mp4";
    store->Put(c);
  }
  EXPECT_TRUE(store->ClearClip("rsu-1", 1));  // queued behind the rows, from any thread
  EXPECT_TRUE(store->ClearClip("rsu-2", 2));  // another unit's id 2: not this row
  EXPECT_TRUE(store->ClearClip("rsu-1", 9));  // no such row
  store->Flush();
  EXPECT_EQ(Query(path, "SELECT conflict_id, clip, max_level FROM conflicts ORDER BY 1"),
            (std::vector<std::string>{"1|NULL|warning", "2|clips/rsu-1-2.mp4|warning"}));
  EXPECT_EQ(Query(path, "SELECT count(*) FROM conflict_samples WHERE conflict_id = 1"),
            std::vector<std::string>{"2"});
  EXPECT_EQ(store->Stats().clips_cleared, 1);
}

TEST(ConflictStore, RetentionByAgeKeepsTheRecentAndTheirSamples) {
  const std::string path = TempPath("age.sqlite");
  int64_t now = 1767225600000 + 100LL * 86400000;  // day 100
  StoreOptions o;
  o.path = path;
  o.retention_days = 30;
  o.now_unix_ms = [&] { return now; };
  auto store = ConflictStore::Open(o);
  for (int day = 0; day < 100; day += 10) {  // days 0, 10, ..., 90
    store->Put(Conflict(1 + day, 1767225600000 + day * 86400000LL));
    store->Put(
        std::vector<CountRow>{{"rsu-1", "main", 1767225600000 + day * 86400000LL, "", 1, 1, 0}});
  }
  store->Flush();
  EXPECT_EQ(Query(path, "SELECT count(*) FROM conflicts"), std::vector<std::string>{"10"});
  store->Maintain();
  // Kept: ended after day 70 (days 70, 80, 90); their samples too, the others' cascade away.
  EXPECT_EQ(Query(path,
                  "SELECT group_concat(conflict_id) FROM (SELECT conflict_id FROM "
                  "conflicts ORDER BY 1)"),
            std::vector<std::string>{"71,81,91"});
  EXPECT_EQ(Query(path, "SELECT count(*) FROM conflict_samples"), std::vector<std::string>{"6"});
  EXPECT_EQ(Query(path, "SELECT count(*) FROM counts_15min"), std::vector<std::string>{"3"});
  EXPECT_EQ(store->Stats().deleted_by_age, 7);
}

TEST(ConflictStore, RetentionBySizeDropsTheOldestFirst) {
  const std::string path = TempPath("size.sqlite");
  StoreOptions o;
  o.path = path;
  o.max_megabytes = 1;
  auto store = ConflictStore::Open(o);
  // 400 conflicts of 100 samples each (~2.6 MB).
  for (int i = 0; i < 400; ++i) store->Put(Conflict(1 + i, 1767225600000 + i * 60000LL, 100));
  store->Flush();
  store->Maintain();
  store->Close();
  // About 60 % must go; whole tenths of what is left are deleted until the file fits.
  EXPECT_GT(store->Stats().deleted_by_size, 200);
  EXPECT_LT(store->Stats().deleted_by_size, 400);
  const auto bytes = fs::file_size(path);
  EXPECT_LE(bytes, 1u << 20) << bytes;
  // What is left is the newest.
  const auto left =
      Query(path, "SELECT min(conflict_id), max(conflict_id), count(*) FROM conflicts");
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].substr(left[0].find('|') + 1, 3), "400") << left[0];
}

TEST(ConflictStore, FullQueueDropsAndCounts) {
  const std::string path = TempPath("full.sqlite");
  StoreOptions o;
  o.path = path;
  o.queue_capacity = 0;
  auto store = ConflictStore::Open(o);
  EXPECT_FALSE(store->Put(Conflict(1, 1767225600000)));
  EXPECT_FALSE(store->Put(std::vector<CountRow>{}));
  store->Close();
  EXPECT_EQ(store->Stats().dropped_queue_full, 2);
  EXPECT_FALSE(store->Put(Conflict(2, 1767225600000)));  // after Close: refused
}

TEST(ConflictStore, AKillMidRunKeepsWhatWasWritten) {
  const std::string path = TempPath("kill.sqlite");
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    StoreOptions o;
    o.path = path;
    auto store = ConflictStore::Open(o);
    for (int i = 0; i < 50; ++i) store->Put(Conflict(1 + i, 1767225600000 + i * 1000LL));
    store->Flush();
    if (write(ready[1], "x", 1) != 1) _exit(3);
    // Goes on writing until it is killed.
    for (int i = 50;; ++i) store->Put(Conflict(1 + i, 1767225600000 + i * 1000LL));
  }
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  usleep(50000);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  // The WAL is recovered on the next open: every flushed conflict is there, with its samples,
  // and the file is consistent.
  StoreOptions o;
  o.path = path;
  auto store = ConflictStore::Open(o);
  EXPECT_GE(store->MaxConflictId("rsu-1"), 50u);
  store->Close();
  EXPECT_EQ(Query(path, "PRAGMA integrity_check"), std::vector<std::string>{"ok"});
  const auto n = Query(path, "SELECT count(*) FROM conflicts WHERE conflict_id <= 50");
  EXPECT_EQ(n, std::vector<std::string>{"50"});
  EXPECT_EQ(Query(path,
                  "SELECT count(*) FROM conflicts c WHERE (SELECT count(*) FROM "
                  "conflict_samples s WHERE s.conflict_id = c.conflict_id) != 2"),
            std::vector<std::string>{"0"});
}

}  // namespace
}  // namespace p2cws::analytics
