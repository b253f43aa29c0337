#include "analytics/conflict_store.h"

#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "core/error.h"

namespace p2cws::analytics {
namespace {

int64_t SteadyMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The migrations, in order: migration k takes the schema from version k - 1 to k. Never edit
// one that has shipped; add the next.
struct Migration {
  int version;
  const char* sql;
};
constexpr Migration kMigrations[] = {
    {1, R"sql(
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
)sql"},
};
constexpr int kLatest = kMigrations[std::size(kMigrations) - 1].version;
static_assert(kLatest == kSchemaVersion, "kSchemaVersion is the last migration's");

std::string Msg(sqlite3* db) { return db != nullptr ? sqlite3_errmsg(db) : "out of memory"; }

void Exec(sqlite3* db, const std::string& sql, const std::string& where) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string m = err != nullptr ? err : Msg(db);
    sqlite3_free(err);
    throw core::Error(where + ": " + m);
  }
}

// A prepared statement, finalised on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK) {
      throw core::Error(std::string("SQL prepare: ") + Msg(db));
    }
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  sqlite3_stmt* get() { return s_; }
  // Runs to completion (a statement without rows).
  void Run() {
    const int rc = sqlite3_step(s_);
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW) throw core::Error(std::string("SQL: ") + Msg(db_));
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

// Binds by position from 1, counting what had to be changed.
class Binder {
 public:
  Binder(sqlite3_stmt* s, const StoreOptions& o, StoreStats* stats)
      : s_(s), max_text_(o.max_text_bytes), stats_(stats) {}
  Binder& Int(int64_t v) {
    sqlite3_bind_int64(s_, ++i_, v);
    return *this;
  }
  Binder& Real(std::optional<double> v) {
    if (v && !std::isfinite(*v)) {
      ++stats_->non_finite_to_null;
      v.reset();
    }
    if (v) {
      sqlite3_bind_double(s_, ++i_, *v);
    } else {
      sqlite3_bind_null(s_, ++i_);
    }
    return *this;
  }
  Binder& Text(const std::optional<std::string>& v) {
    if (!v) {
      sqlite3_bind_null(s_, ++i_);
      return *this;
    }
    std::string t = *v;
    if (t.size() > max_text_) {
      ++stats_->texts_cut;
      t.resize(max_text_);
      // Not in the middle of a UTF-8 sequence.
      while (!t.empty() && (static_cast<unsigned char>(t.back()) & 0xC0) == 0x80) t.pop_back();
      if (!t.empty() && (static_cast<unsigned char>(t.back()) & 0x80) != 0) t.pop_back();
    }
    sqlite3_bind_text(s_, ++i_, t.data(), static_cast<int>(t.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Binder& Blob(const std::vector<uint8_t>& v) {
    if (v.empty()) {
      sqlite3_bind_null(s_, ++i_);
    } else {
      sqlite3_bind_blob(s_, ++i_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    }
    return *this;
  }

 private:
  sqlite3_stmt* s_;
  size_t max_text_;
  StoreStats* stats_;
  int i_ = 0;
};

int ReadVersion(sqlite3* db) {
  Stmt has(db,
           "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_version'");
  if (sqlite3_step(has.get()) != SQLITE_ROW) throw core::Error(Msg(db));
  if (sqlite3_column_int(has.get(), 0) == 0) return 0;
  Stmt v(db, "SELECT coalesce(max(version), 0) FROM schema_version");
  if (sqlite3_step(v.get()) != SQLITE_ROW) throw core::Error(Msg(db));
  return sqlite3_column_int(v.get(), 0);
}

}  // namespace

int ConflictStore::SchemaVersionOf(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string m = Msg(db);
    sqlite3_close(db);
    throw core::Error(path + ": " + m);
  }
  try {
    const int v = ReadVersion(db);
    sqlite3_close(db);
    return v;
  } catch (const core::Error& e) {
    sqlite3_close(db);
    throw core::Error(path + ": " + e.what());
  }
}

std::unique_ptr<ConflictStore> ConflictStore::Open(const StoreOptions& options) {
  std::unique_ptr<ConflictStore> s(new ConflictStore(options));
  const std::string& path = options.path;
  if (path.empty()) throw core::Error("conflict store: no path");
  std::error_code ec;
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (options.truncate) {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      std::filesystem::remove(path + suffix, ec);
    }
  }
  if (sqlite3_open_v2(path.c_str(), &s->db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string m = Msg(s->db_);
    sqlite3_close(s->db_);
    s->db_ = nullptr;
    throw core::Error(path + ": cannot open the conflict store: " + m);
  }
  try {
    sqlite3_busy_timeout(s->db_, 5000);
    // Before the first table: freed pages can then be given back (retention by size).
    Exec(s->db_, "PRAGMA auto_vacuum = INCREMENTAL", path);
    Exec(s->db_, "PRAGMA journal_mode = WAL", path);
    Exec(s->db_, "PRAGMA synchronous = NORMAL", path);
    Exec(s->db_, "PRAGMA foreign_keys = ON", path);
    int version = 0;
    try {
      version = ReadVersion(s->db_);
    } catch (const core::Error& e) {
      throw core::Error(path + ": not an SQLite conflict store (" + e.what() + ")");
    }
    if (version > kLatest) {
      throw core::Error(path + ": schema version " + std::to_string(version) +
                        " is newer than this build's " + std::to_string(kLatest) +
                        " (an older p2cws on a newer database)");
    }
    if (version == 0) {
      Exec(s->db_,
           "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL, "
           "applied_unix_ms INTEGER NOT NULL)",
           path);
    }
    for (const Migration& m : kMigrations) {
      if (m.version <= version) continue;
      Exec(s->db_, "BEGIN IMMEDIATE", path);
      try {
        Exec(s->db_, m.sql, path + ": migration to version " + std::to_string(m.version));
        Stmt v(s->db_, "INSERT INTO schema_version (version, applied_unix_ms) VALUES (?, ?)");
        sqlite3_bind_int(v.get(), 1, m.version);
        sqlite3_bind_int64(v.get(), 2, s->Now());
        v.Run();
        Exec(s->db_, "COMMIT", path);
      } catch (...) {
        sqlite3_exec(s->db_, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
    }
    Stmt ids(s->db_, "SELECT rsu_id, max(conflict_id) FROM conflicts GROUP BY rsu_id");
    while (sqlite3_step(ids.get()) == SQLITE_ROW) {
      const auto* rsu = reinterpret_cast<const char*>(sqlite3_column_text(ids.get(), 0));
      s->max_ids_[rsu != nullptr ? rsu : ""] =
          static_cast<uint64_t>(sqlite3_column_int64(ids.get(), 1));
    }
    s->ApplyRetention();
  } catch (const core::Error& e) {
    sqlite3_close(s->db_);
    s->db_ = nullptr;
    const std::string what = e.what();
    throw core::Error(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
  s->last_maintenance_steady_ms_ = SteadyMs();
  s->thread_ = std::thread([p = s.get()] { p->Loop(); });
  return s;
}

ConflictStore::~ConflictStore() { Close(); }

int64_t ConflictStore::Now() const {
  if (options_.now_unix_ms) return options_.now_unix_ms();
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

uint64_t ConflictStore::MaxConflictId(const std::string& rsu_id) const {
  const auto it = max_ids_.find(rsu_id);
  return it == max_ids_.end() ? 0 : it->second;
}

bool ConflictStore::Enqueue(Item item, bool force) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return false;
    if (!force && queue_.size() >= options_.queue_capacity) {
      ++stats_.dropped_queue_full;
      return false;
    }
    queue_.push_back(std::move(item));
    ++enqueued_;
  }
  cv_.notify_one();
  return true;
}

bool ConflictStore::Put(FinishedConflict conflict) { return Enqueue(std::move(conflict), false); }
bool ConflictStore::Put(std::vector<CountRow> rows) { return Enqueue(std::move(rows), false); }
bool ConflictStore::Put(CameraRow camera) { return Enqueue(std::move(camera), false); }
bool ConflictStore::ClearClip(const std::string& rsu_id, uint64_t conflict_id) {
  return Enqueue(ClearClipRequest{rsu_id, conflict_id}, false);
}

void ConflictStore::Flush() {
  std::unique_lock<std::mutex> lock(mu_);
  const uint64_t target = enqueued_;
  done_cv_.wait(lock, [&] { return written_ >= target || finished_; });
}

void ConflictStore::Maintain() {
  if (Enqueue(MaintainRequest{}, true)) Flush();
}

void ConflictStore::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return;
    closed_ = true;
    stop_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
  if (db_ != nullptr) {
    sqlite3_exec(db_, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
    db_ = nullptr;
  }
}

StoreStats ConflictStore::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void ConflictStore::LogError(const std::string& what) {
  const int64_t now = SteadyMs();
  if (now - last_error_log_ms_.load() < 10000) return;
  last_error_log_ms_ = now;
  spdlog::error("conflict store {}: {}", options_.path, what);
}

void ConflictStore::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    const auto period = std::chrono::milliseconds(
        static_cast<int64_t>(std::max(1.0, options_.maintenance_period_s) * 1000));
    cv_.wait_for(lock, period, [&] { return stop_ || !queue_.empty(); });
    std::deque<Item> batch;
    batch.swap(queue_);
    const bool stopping = stop_;
    lock.unlock();
    if (!batch.empty()) WriteBatch(batch);
    if (SteadyMs() - last_maintenance_steady_ms_ >=
        static_cast<int64_t>(options_.maintenance_period_s * 1000)) {
      ApplyRetention();
      last_maintenance_steady_ms_ = SteadyMs();
    }
    lock.lock();
    written_ += batch.size();
    done_cv_.notify_all();
    if (stopping && queue_.empty()) break;
  }
  finished_ = true;
  done_cv_.notify_all();
}

void ConflictStore::WriteBatch(std::deque<Item>& batch) {
  bool maintain = false;
  try {
    Exec(db_, "BEGIN IMMEDIATE", options_.path);
  } catch (const core::Error& e) {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.write_errors;
    LogError(e.what());
    return;
  }
  for (const Item& item : batch) {
    try {
      if (const auto* c = std::get_if<FinishedConflict>(&item)) {
        WriteConflict(*c);
      } else if (const auto* rows = std::get_if<std::vector<CountRow>>(&item)) {
        WriteCounts(*rows);
      } else if (const auto* cam = std::get_if<CameraRow>(&item)) {
        WriteCamera(*cam);
      } else if (const auto* cc = std::get_if<ClearClipRequest>(&item)) {
        WriteClearClip(*cc);
      } else {
        maintain = true;
      }
    } catch (const core::Error& e) {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.write_errors;
      LogError(e.what());
    }
  }
  try {
    Exec(db_, "COMMIT", options_.path);
  } catch (const core::Error& e) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    std::lock_guard<std::mutex> lock(mu_);
    stats_.write_errors += static_cast<int64_t>(batch.size());
    LogError(e.what());
  }
  if (maintain) ApplyRetention();
}

void ConflictStore::WriteClearClip(const ClearClipRequest& c) {
  StoreStats local;
  Stmt up(db_,
          "UPDATE conflicts SET clip = NULL WHERE rsu_id = ? AND conflict_id = ? AND clip IS NOT "
          "NULL");
  Binder(up.get(), options_, &local).Text(c.rsu_id).Int(static_cast<int64_t>(c.conflict_id));
  up.Run();
  const int changed = sqlite3_changes(db_);
  std::lock_guard<std::mutex> lock(mu_);
  stats_.clips_cleared += changed;
}

void ConflictStore::WriteConflict(const FinishedConflict& fc) {
  const ConflictRecord& r = fc.record;
  StoreStats local;
  // A conflict written again (same unit, same id) replaces the earlier row and its samples.
  Exec(db_, "SAVEPOINT conflict", options_.path);
  try {
    {
      Stmt del(db_, "DELETE FROM conflicts WHERE rsu_id = ? AND conflict_id = ?");
      Binder(del.get(), options_, &local).Text(r.rsu_id).Int(static_cast<int64_t>(r.conflict_id));
      del.Run();
    }
    Stmt ins(db_,
             "INSERT INTO conflicts (rsu_id, conflict_id, camera, crosswalk_id, lane_id, maneuver, "
             "pedestrian_id, vehicle_id, vehicle_source, vehicle_class, start_unix_ms, "
             "end_unix_ms, max_level, min_ttc_s, pet_s, min_distance_m, vehicle_speed_mps, "
             "pedestrian_speed_mps, p_cross_max, point_x_m, point_y_m, clip) VALUES "
             "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    Binder(ins.get(), options_, &local)
        .Text(r.rsu_id)
        .Int(static_cast<int64_t>(r.conflict_id))
        .Text(r.camera)
        .Text(r.crosswalk_id)
        .Text(r.lane_id)
        .Text(r.maneuver)
        .Int(r.pedestrian_id)
        .Int(r.vehicle_id)
        .Text(r.vehicle_source)
        .Text(r.vehicle_class)
        .Int(r.start_unix_ms)
        .Int(r.end_unix_ms)
        .Text(std::string(core::LevelName(r.max_level)))
        .Real(r.min_ttc_s)
        .Real(r.pet_s)
        .Real(r.min_distance_m)
        .Real(r.vehicle_speed_mps)
        .Real(r.pedestrian_speed_mps)
        .Real(r.p_cross_max)
        .Real(r.point_x_m)
        .Real(r.point_y_m)
        .Text(r.clip);
    ins.Run();
    Stmt smp(db_,
             "INSERT OR REPLACE INTO conflict_samples (rsu_id, conflict_id, t_unix_ms, level, "
             "ttc_s, min_distance_m, pedestrian_x_m, pedestrian_y_m, vehicle_x_m, vehicle_y_m, "
             "vehicle_speed_mps, pedestrian_speed_mps, p_cross) VALUES "
             "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (const ConflictSample& s : fc.samples) {
      Binder(smp.get(), options_, &local)
          .Text(r.rsu_id)
          .Int(static_cast<int64_t>(r.conflict_id))
          .Int(s.t_unix_ms)
          .Text(std::string(core::LevelName(s.level)))
          .Real(s.ttc_s)
          .Real(s.min_distance_m)
          .Real(s.pedestrian_x_m)
          .Real(s.pedestrian_y_m)
          .Real(s.vehicle_x_m)
          .Real(s.vehicle_y_m)
          .Real(s.vehicle_speed_mps)
          .Real(s.pedestrian_speed_mps)
          .Real(s.p_cross);
      smp.Run();
    }
    Exec(db_, "RELEASE conflict", options_.path);
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK TO conflict; RELEASE conflict", nullptr, nullptr, nullptr);
    throw;
  }
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.conflicts_written;
  stats_.samples_written += static_cast<int64_t>(fc.samples.size());
  stats_.texts_cut += local.texts_cut;
  stats_.non_finite_to_null += local.non_finite_to_null;
}

void ConflictStore::WriteCounts(const std::vector<CountRow>& rows) {
  StoreStats local;
  // A restart within an interval adds to its row.
  Stmt up(db_,
          "INSERT INTO counts_15min (rsu_id, camera, bucket_unix_ms, crosswalk_id, pedestrians, "
          "vehicles, crossings) VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT (rsu_id, camera, "
          "bucket_unix_ms, crosswalk_id) DO UPDATE SET pedestrians = pedestrians + "
          "excluded.pedestrians, vehicles = vehicles + excluded.vehicles, crossings = crossings "
          "+ excluded.crossings");
  for (const CountRow& c : rows) {
    Binder(up.get(), options_, &local)
        .Text(c.rsu_id)
        .Text(c.camera)
        .Int(c.bucket_unix_ms)
        .Text(c.crosswalk_id)
        .Int(c.pedestrians)
        .Int(c.vehicles)
        .Int(c.crossings);
    up.Run();
  }
  std::lock_guard<std::mutex> lock(mu_);
  stats_.count_rows_written += static_cast<int64_t>(rows.size());
  stats_.texts_cut += local.texts_cut;
}

void ConflictStore::WriteCamera(const CameraRow& c) {
  StoreStats local;
  Stmt up(db_,
          "INSERT OR REPLACE INTO cameras (rsu_id, camera, updated_unix_ms, width_px, height_px, "
          "image_jpeg, px_to_m, site_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  Binder(up.get(), options_, &local)
      .Text(c.rsu_id)
      .Text(c.camera)
      .Int(c.updated_unix_ms)
      .Int(c.width_px)
      .Int(c.height_px)
      .Blob(c.image_jpeg)
      .Text(c.px_to_m ? std::optional(c.px_to_m->dump()) : std::nullopt);
  // The site is bounded by the site file's own limits, not max_text_bytes.
  const std::string site = c.site_json.dump();
  sqlite3_bind_text(up.get(), 8, site.data(), static_cast<int>(site.size()), SQLITE_TRANSIENT);
  up.Run();
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.cameras_written;
  stats_.texts_cut += local.texts_cut;
}

void ConflictStore::ApplyRetention() {
  try {
    int64_t by_age = 0, by_size = 0;
    if (options_.retention_days > 0) {
      const int64_t cutoff = Now() - static_cast<int64_t>(options_.retention_days) * 86400000;
      Stmt del(db_, "DELETE FROM conflicts WHERE end_unix_ms < ?");
      sqlite3_bind_int64(del.get(), 1, cutoff);
      del.Run();
      by_age = sqlite3_changes(db_);
      Stmt cnt(db_, "DELETE FROM counts_15min WHERE bucket_unix_ms + 900000 <= ?");
      sqlite3_bind_int64(cnt.get(), 1, cutoff);
      cnt.Run();
    }
    auto file_bytes = [&] {
      Stmt pc(db_, "SELECT page_count * page_size FROM pragma_page_count(), pragma_page_size()");
      return sqlite3_step(pc.get()) == SQLITE_ROW ? sqlite3_column_int64(pc.get(), 0) : 0;
    };
    Exec(db_, "PRAGMA incremental_vacuum", options_.path);
    if (options_.max_megabytes > 0) {
      const auto cap = static_cast<int64_t>(options_.max_megabytes * 1024 * 1024);
      for (int round = 0; round < 64 && file_bytes() > cap; ++round) {
        Stmt n(db_, "SELECT count(*) FROM conflicts");
        if (sqlite3_step(n.get()) != SQLITE_ROW) break;
        const int64_t rows = sqlite3_column_int64(n.get(), 0);
        if (rows == 0) break;
        Stmt del(db_,
                 "DELETE FROM conflicts WHERE rowid IN (SELECT rowid FROM conflicts ORDER BY "
                 "end_unix_ms LIMIT ?)");
        sqlite3_bind_int64(del.get(), 1, std::max<int64_t>(1, rows / 10));
        del.Run();
        by_size += sqlite3_changes(db_);
        Exec(db_, "PRAGMA incremental_vacuum", options_.path);
      }
    }
    std::lock_guard<std::mutex> lock(mu_);
    stats_.deleted_by_age += by_age;
    stats_.deleted_by_size += by_size;
  } catch (const core::Error& e) {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.write_errors;
    LogError(std::string("retention: ") + e.what());
  }
}

}  // namespace p2cws::analytics
