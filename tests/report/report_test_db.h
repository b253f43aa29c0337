// Test databases with the schema of docs/ANALYTICS.md (version 1), written here by hand (the
// store's own writer is separate code; these statements are the document's, column for
// column), and hand-made rows.
#pragma once

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace p2cws::testing {

inline const char* kSchemaV1 = R"SQL(
CREATE TABLE schema_version (
  version INTEGER NOT NULL,
  applied_unix_ms INTEGER NOT NULL
);
CREATE TABLE conflicts (
  rsu_id TEXT NOT NULL,
  conflict_id INTEGER NOT NULL,
  camera TEXT NOT NULL,
  crosswalk_id TEXT,
  lane_id TEXT,
  maneuver TEXT NOT NULL,
  pedestrian_id INTEGER NOT NULL,
  vehicle_id INTEGER NOT NULL,
  vehicle_source TEXT NOT NULL,
  vehicle_class TEXT NOT NULL,
  start_unix_ms INTEGER NOT NULL,
  end_unix_ms INTEGER NOT NULL,
  max_level TEXT NOT NULL,
  min_ttc_s REAL,
  pet_s REAL,
  min_distance_m REAL,
  vehicle_speed_mps REAL,
  pedestrian_speed_mps REAL,
  p_cross_max REAL,
  point_x_m REAL,
  point_y_m REAL,
  clip TEXT,
  PRIMARY KEY (rsu_id, conflict_id)
);
CREATE INDEX conflicts_by_start ON conflicts (start_unix_ms);
CREATE TABLE conflict_samples (
  rsu_id TEXT NOT NULL,
  conflict_id INTEGER NOT NULL,
  t_unix_ms INTEGER NOT NULL,
  level TEXT NOT NULL,
  ttc_s REAL,
  min_distance_m REAL,
  pedestrian_x_m REAL, pedestrian_y_m REAL,
  vehicle_x_m REAL, vehicle_y_m REAL,
  vehicle_speed_mps REAL,
  pedestrian_speed_mps REAL,
  p_cross REAL,
  PRIMARY KEY (rsu_id, conflict_id, t_unix_ms),
  FOREIGN KEY (rsu_id, conflict_id) REFERENCES conflicts (rsu_id, conflict_id) ON DELETE CASCADE
);
CREATE TABLE counts_15min (
  rsu_id TEXT NOT NULL,
  camera TEXT NOT NULL,
  bucket_unix_ms INTEGER NOT NULL,
  crosswalk_id TEXT NOT NULL,
  pedestrians INTEGER NOT NULL,
  vehicles INTEGER NOT NULL,
  crossings INTEGER NOT NULL,
  PRIMARY KEY (rsu_id, camera, bucket_unix_ms, crosswalk_id)
);
CREATE TABLE cameras (
  rsu_id TEXT NOT NULL,
  camera TEXT NOT NULL,
  updated_unix_ms INTEGER NOT NULL,
  width_px INTEGER NOT NULL,
  height_px INTEGER NOT NULL,
  image_jpeg BLOB,
  px_to_m TEXT,
  site_json TEXT NOT NULL,
  PRIMARY KEY (rsu_id, camera)
);
)SQL";

// 2026-01-01T00:00:00Z, the offline run's start (docs/ARCHITECTURE.md).
constexpr int64_t kJan1Ms = 1767225600000;
constexpr int64_t kHourMs = 3600 * 1000;

struct TestConflict {
  std::string rsu_id = "rsu-a";
  int64_t conflict_id = 1;
  std::string camera = "main";
  std::optional<std::string> crosswalk_id = std::string("cw1");
  std::string maneuver = "straight";
  int64_t start_unix_ms = kJan1Ms;
  std::string max_level = "warning";
  std::optional<double> min_ttc_s = 2.0;
  std::optional<double> pet_s = 1.2;
  std::optional<double> min_distance_m = 0.8;
  std::optional<double> point_x_m = 5.0, point_y_m = 5.0;
  std::optional<std::string> clip;
};

class TestDb {
 public:
  // A fresh database at `path`: every table of version 1, schema_version holding `version`.
  explicit TestDb(const std::string& path, int version = 1) : path_(path) {
    std::filesystem::remove(path);
    EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK);
    Exec(kSchemaV1);
    Exec("INSERT INTO schema_version VALUES (" + std::to_string(version) + ", 0)");
  }
  ~TestDb() { sqlite3_close(db_); }
  TestDb(const TestDb&) = delete;
  TestDb& operator=(const TestDb&) = delete;

  void Exec(const std::string& sql) {
    char* err = nullptr;
    const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
    EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (err != nullptr ? err : "");
    sqlite3_free(err);
  }

  void AddConflict(const TestConflict& c) {
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db_,
                                 "INSERT INTO conflicts VALUES (?1, ?2, ?3, ?4, 'lane1', ?5, 7, 9, "
                                 "'camera', 'car', ?6, ?7, ?8, ?9, ?10, ?11, 11.1, 1.4, 0.9, ?12, "
                                 "?13, ?14)",
                                 -1, &s, nullptr),
              SQLITE_OK)
        << sqlite3_errmsg(db_);
    sqlite3_bind_text(s, 1, c.rsu_id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(s, 2, c.conflict_id);
    sqlite3_bind_text(s, 3, c.camera.c_str(), -1, SQLITE_TRANSIENT);
    BindText(s, 4, c.crosswalk_id);
    sqlite3_bind_text(s, 5, c.maneuver.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(s, 6, c.start_unix_ms);
    sqlite3_bind_int64(s, 7, c.start_unix_ms + 3000);
    sqlite3_bind_text(s, 8, c.max_level.c_str(), -1, SQLITE_TRANSIENT);
    BindReal(s, 9, c.min_ttc_s);
    BindReal(s, 10, c.pet_s);
    BindReal(s, 11, c.min_distance_m);
    BindReal(s, 12, c.point_x_m);
    BindReal(s, 13, c.point_y_m);
    BindText(s, 14, c.clip);
    EXPECT_EQ(sqlite3_step(s), SQLITE_DONE) << sqlite3_errmsg(db_);
    sqlite3_finalize(s);
  }

  void AddCount(const std::string& rsu, int64_t bucket_unix_ms, const std::string& crosswalk,
                int pedestrians, int vehicles, const std::string& camera = "main") {
    Exec("INSERT INTO counts_15min VALUES ('" + rsu + "', '" + camera + "', " +
         std::to_string(bucket_unix_ms) + ", '" + crosswalk + "', " + std::to_string(pedestrians) +
         ", " + std::to_string(vehicles) + ", 0)");
  }

  void AddCamera(const std::string& rsu, const std::string& camera, int width, int height,
                 const std::vector<unsigned char>& jpeg, const std::optional<std::string>& px_to_m,
                 const std::string& site_json) {
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db_, "INSERT INTO cameras VALUES (?1, ?2, 0, ?3, ?4, ?5, ?6, ?7)",
                                 -1, &s, nullptr),
              SQLITE_OK);
    sqlite3_bind_text(s, 1, rsu.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 2, camera.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(s, 3, width);
    sqlite3_bind_int(s, 4, height);
    if (jpeg.empty()) {
      sqlite3_bind_null(s, 5);
    } else {
      sqlite3_bind_blob(s, 5, jpeg.data(), static_cast<int>(jpeg.size()), SQLITE_TRANSIENT);
    }
    BindText(s, 6, px_to_m);
    sqlite3_bind_text(s, 7, site_json.c_str(), -1, SQLITE_TRANSIENT);
    EXPECT_EQ(sqlite3_step(s), SQLITE_DONE) << sqlite3_errmsg(db_);
    sqlite3_finalize(s);
  }

  const std::string& path() const { return path_; }

 private:
  static void BindText(sqlite3_stmt* s, int i, const std::optional<std::string>& v) {
    if (v) {
      sqlite3_bind_text(s, i, v->c_str(), -1, SQLITE_TRANSIENT);
    } else {
      sqlite3_bind_null(s, i);
    }
  }
  static void BindReal(sqlite3_stmt* s, int i, const std::optional<double>& v) {
    if (v) {
      sqlite3_bind_double(s, i, *v);
    } else {
      sqlite3_bind_null(s, i);
    }
  }
  std::string path_;
  sqlite3* db_ = nullptr;
};

// A fresh, empty folder for one test's files.
inline std::string TestDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("p2cws_report_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// The affine ground plane of the tests: x = 0.05 u - 10, y = 20 - 0.05 v (20 px per metre,
// image v down = north decreasing), so metres (5, 5) are pixel (300, 300).
inline const char* kAffinePxToM = "[[0.05, 0, -10], [0, -0.05, 20], [0, 0, 1]]";

inline const char* kSiteJson =
    R"({"crosswalks": [{"id": "cw1", "polygon_m": [[2, 2], [8, 2], [8, 6], [2, 6]]}],)"
    R"( "lanes": [{"id": "lane1", "centerline_m": [[0, 4], [12, 4]]}]})";

}  // namespace p2cws::testing
