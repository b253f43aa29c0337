#include "report/load.h"

#include <sqlite3.h>

#include <algorithm>
#include <map>
#include <memory>
#include <set>
#include <tuple>

#include "core/error.h"

namespace p2cws::report {

const char* const kSchemaVersionQuery = "SELECT MAX(version) FROM schema_version";
const char* const kConflictsQuery =
    "SELECT rsu_id, conflict_id, camera, crosswalk_id, lane_id, maneuver, pedestrian_id, "
    "vehicle_id, vehicle_source, vehicle_class, start_unix_ms, end_unix_ms, max_level, "
    "min_ttc_s, pet_s, min_distance_m, vehicle_speed_mps, pedestrian_speed_mps, p_cross_max, "
    "point_x_m, point_y_m, clip FROM conflicts WHERE start_unix_ms >= ?1 AND start_unix_ms < ?2 "
    "ORDER BY start_unix_ms, rsu_id, conflict_id";
const char* const kCountsQuery =
    "SELECT rsu_id, camera, bucket_unix_ms, crosswalk_id, pedestrians, vehicles, crossings "
    "FROM counts_15min WHERE bucket_unix_ms >= ?1 AND bucket_unix_ms < ?2 "
    "ORDER BY bucket_unix_ms, rsu_id, camera, crosswalk_id";
const char* const kCamerasQuery =
    "SELECT rsu_id, camera, updated_unix_ms, width_px, height_px, image_jpeg, px_to_m, site_json "
    "FROM cameras ORDER BY rsu_id, camera";

namespace {

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct StmtFinalizer {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Db = std::unique_ptr<sqlite3, DbCloser>;
using Stmt = std::unique_ptr<sqlite3_stmt, StmtFinalizer>;

// What a failed call means for the user, with the file's name first.
core::Error DbError(const std::string& path, sqlite3* db, int rc, const std::string& doing) {
  std::string msg = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  const int primary = rc & 0xff;
  if (primary == SQLITE_NOTADB) {
    return core::Error(path + ": not an SQLite database (" + msg + ")");
  }
  if (msg.rfind("no such table", 0) == 0 || msg.rfind("no such column", 0) == 0) {
    return core::Error(path + ": not a P2CWS conflict database of schema version " +
                       std::to_string(kSchemaVersion) + " (" + msg +
                       "; docs/ANALYTICS.md lists the tables)");
  }
  return core::Error(path + ": " + doing + ": " + msg);
}

Stmt Prepare(const std::string& path, sqlite3* db, const char* sql) {
  sqlite3_stmt* s = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql, -1, &s, nullptr);
  if (rc != SQLITE_OK) throw DbError(path, db, rc, "reading");
  return Stmt(s);
}

// Steps once; true when a row is there, false when done.
bool Step(const std::string& path, sqlite3* db, sqlite3_stmt* s) {
  const int rc = sqlite3_step(s);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw DbError(path, db, rc, "reading");
}

std::string Text(sqlite3_stmt* s, int col) {
  const auto* t = sqlite3_column_text(s, col);
  return t != nullptr ? reinterpret_cast<const char*>(t) : "";
}
std::optional<std::string> OptText(sqlite3_stmt* s, int col) {
  if (sqlite3_column_type(s, col) == SQLITE_NULL) return std::nullopt;
  return Text(s, col);
}
std::optional<double> OptReal(sqlite3_stmt* s, int col) {
  if (sqlite3_column_type(s, col) == SQLITE_NULL) return std::nullopt;
  return sqlite3_column_double(s, col);
}
int64_t Int(sqlite3_stmt* s, int col) { return sqlite3_column_int64(s, col); }

void BindRange(sqlite3_stmt* s, const TimeRange& range) {
  sqlite3_bind_int64(s, 1, range.from_unix_ms);
  sqlite3_bind_int64(s, 2, range.to_unix_ms);
}

void CheckSchemaVersion(const std::string& path, sqlite3* db) {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v2(db, kSchemaVersionQuery, -1, &raw, nullptr);
  Stmt s(raw);
  if (rc != SQLITE_OK) {
    const std::string msg = sqlite3_errmsg(db);
    if (msg.rfind("no such table", 0) == 0) {
      throw core::Error(path + ": not a P2CWS conflict database (no table schema_version)");
    }
    throw DbError(path, db, rc, "reading schema_version");
  }
  if (!Step(path, db, s.get()) || sqlite3_column_type(s.get(), 0) == SQLITE_NULL) {
    throw core::Error(path + ": schema_version is empty (not a finished P2CWS conflict database)");
  }
  const int64_t version = Int(s.get(), 0);
  if (version != kSchemaVersion) {
    throw core::Error(path + ": schema version " + std::to_string(version) + ", this p2cws reads " +
                      "version " + std::to_string(kSchemaVersion) +
                      (version > kSchemaVersion ? " (the database is newer: update p2cws)" : "") +
                      " (docs/ANALYTICS.md)");
  }
}

}  // namespace

ConflictData LoadSqlite(const std::string& path, const TimeRange& range) {
  sqlite3* raw = nullptr;
  // Read-only, no URI, no mutex (one thread): the report never creates or changes a database.
  const int rc =
      sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) {
    throw core::Error(path + ": cannot open the database (" +
                      std::string(raw != nullptr ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)) + ")");
  }
  CheckSchemaVersion(path, db.get());

  ConflictData data;
  data.sources.push_back(path);
  {
    Stmt s = Prepare(path, db.get(), kConflictsQuery);
    BindRange(s.get(), range);
    while (Step(path, db.get(), s.get())) {
      ConflictRow r;
      sqlite3_stmt* q = s.get();
      r.rsu_id = Text(q, 0);
      r.conflict_id = Int(q, 1);
      r.camera = Text(q, 2);
      r.crosswalk_id = OptText(q, 3);
      r.lane_id = OptText(q, 4);
      r.maneuver = Text(q, 5);
      r.pedestrian_id = Int(q, 6);
      r.vehicle_id = Int(q, 7);
      r.vehicle_source = Text(q, 8);
      r.vehicle_class = Text(q, 9);
      r.start_unix_ms = Int(q, 10);
      r.end_unix_ms = Int(q, 11);
      r.max_level = Text(q, 12);
      r.min_ttc_s = OptReal(q, 13);
      r.pet_s = OptReal(q, 14);
      r.min_distance_m = OptReal(q, 15);
      r.vehicle_speed_mps = OptReal(q, 16);
      r.pedestrian_speed_mps = OptReal(q, 17);
      r.p_cross_max = OptReal(q, 18);
      r.point_x_m = OptReal(q, 19);
      r.point_y_m = OptReal(q, 20);
      r.clip = OptText(q, 21);
      r.source = path;
      data.conflicts.push_back(std::move(r));
    }
  }
  {
    Stmt s = Prepare(path, db.get(), kCountsQuery);
    BindRange(s.get(), range);
    while (Step(path, db.get(), s.get())) {
      sqlite3_stmt* q = s.get();
      data.counts.push_back(
          {Text(q, 0), Text(q, 1), Int(q, 2), Text(q, 3), Int(q, 4), Int(q, 5), Int(q, 6)});
    }
  }
  {
    Stmt s = Prepare(path, db.get(), kCamerasQuery);
    while (Step(path, db.get(), s.get())) {
      sqlite3_stmt* q = s.get();
      CameraRow c;
      c.rsu_id = Text(q, 0);
      c.camera = Text(q, 1);
      c.updated_unix_ms = Int(q, 2);
      c.width_px = static_cast<int>(Int(q, 3));
      c.height_px = static_cast<int>(Int(q, 4));
      if (sqlite3_column_type(q, 5) != SQLITE_NULL) {
        const auto* blob = static_cast<const unsigned char*>(sqlite3_column_blob(q, 5));
        c.image_jpeg.assign(blob, blob + sqlite3_column_bytes(q, 5));
      }
      c.px_to_m = OptText(q, 6);
      c.site_json = Text(q, 7);
      c.source = path;
      data.cameras.push_back(std::move(c));
    }
  }
  return data;
}

void Merge(ConflictData& into, ConflictData from) {
  using ConflictKey = std::tuple<std::string, int64_t>;
  using CountKey = std::tuple<int64_t, std::string, std::string, std::string>;
  std::set<ConflictKey> conflict_keys;
  for (const auto& c : into.conflicts) conflict_keys.insert({c.rsu_id, c.conflict_id});
  for (auto& c : from.conflicts) {
    if (!conflict_keys.insert({c.rsu_id, c.conflict_id}).second) {
      ++into.duplicates_dropped;
      continue;
    }
    into.conflicts.push_back(std::move(c));
  }
  std::sort(into.conflicts.begin(), into.conflicts.end(), [](const auto& a, const auto& b) {
    return std::tie(a.start_unix_ms, a.rsu_id, a.conflict_id) <
           std::tie(b.start_unix_ms, b.rsu_id, b.conflict_id);
  });

  std::set<CountKey> count_keys;
  for (const auto& c : into.counts) {
    count_keys.insert({c.bucket_unix_ms, c.rsu_id, c.camera, c.crosswalk_id});
  }
  for (auto& c : from.counts) {
    if (!count_keys.insert({c.bucket_unix_ms, c.rsu_id, c.camera, c.crosswalk_id}).second) {
      ++into.duplicates_dropped;
      continue;
    }
    into.counts.push_back(std::move(c));
  }
  std::sort(into.counts.begin(), into.counts.end(), [](const auto& a, const auto& b) {
    return std::tie(a.bucket_unix_ms, a.rsu_id, a.camera, a.crosswalk_id) <
           std::tie(b.bucket_unix_ms, b.rsu_id, b.camera, b.crosswalk_id);
  });

  for (auto& c : from.cameras) {
    auto it = std::find_if(into.cameras.begin(), into.cameras.end(), [&](const CameraRow& x) {
      return x.rsu_id == c.rsu_id && x.camera == c.camera;
    });
    if (it == into.cameras.end()) {
      into.cameras.push_back(std::move(c));
      continue;
    }
    ++into.duplicates_dropped;
    if (c.updated_unix_ms > it->updated_unix_ms) *it = std::move(c);
  }
  into.duplicates_dropped += from.duplicates_dropped;
  for (auto& s : from.sources) into.sources.push_back(std::move(s));
}

}  // namespace p2cws::report
