#include "collect/pg_store.h"

#include <libpq-fe.h>

#include <array>
#include <charconv>
#include <chrono>
#include <optional>
#include <regex>

namespace p2cws::collect {

const char* const kPostgresSchema = R"SQL(
CREATE TABLE IF NOT EXISTS schema_version (
  version BIGINT NOT NULL,
  applied_unix_ms BIGINT NOT NULL
);
CREATE TABLE IF NOT EXISTS conflicts (
  rsu_id TEXT NOT NULL,
  conflict_id BIGINT NOT NULL,
  camera TEXT NOT NULL,
  crosswalk_id TEXT,
  lane_id TEXT,
  maneuver TEXT NOT NULL,
  pedestrian_id BIGINT NOT NULL,
  vehicle_id BIGINT NOT NULL,
  vehicle_source TEXT NOT NULL,
  vehicle_class TEXT NOT NULL,
  start_unix_ms BIGINT NOT NULL,
  end_unix_ms BIGINT NOT NULL,
  max_level TEXT NOT NULL,
  min_ttc_s DOUBLE PRECISION,
  pet_s DOUBLE PRECISION,
  min_distance_m DOUBLE PRECISION,
  vehicle_speed_mps DOUBLE PRECISION,
  pedestrian_speed_mps DOUBLE PRECISION,
  p_cross_max DOUBLE PRECISION,
  point_x_m DOUBLE PRECISION,
  point_y_m DOUBLE PRECISION,
  clip TEXT,
  PRIMARY KEY (rsu_id, conflict_id)
);
CREATE INDEX IF NOT EXISTS conflicts_by_start ON conflicts (start_unix_ms);
CREATE TABLE IF NOT EXISTS conflict_samples (
  rsu_id TEXT NOT NULL,
  conflict_id BIGINT NOT NULL,
  t_unix_ms BIGINT NOT NULL,
  level TEXT NOT NULL,
  ttc_s DOUBLE PRECISION,
  min_distance_m DOUBLE PRECISION,
  pedestrian_x_m DOUBLE PRECISION, pedestrian_y_m DOUBLE PRECISION,
  vehicle_x_m DOUBLE PRECISION, vehicle_y_m DOUBLE PRECISION,
  vehicle_speed_mps DOUBLE PRECISION,
  pedestrian_speed_mps DOUBLE PRECISION,
  p_cross DOUBLE PRECISION,
  PRIMARY KEY (rsu_id, conflict_id, t_unix_ms),
  FOREIGN KEY (rsu_id, conflict_id) REFERENCES conflicts (rsu_id, conflict_id) ON DELETE CASCADE
);
CREATE TABLE IF NOT EXISTS counts_15min (
  rsu_id TEXT NOT NULL,
  camera TEXT NOT NULL,
  bucket_unix_ms BIGINT NOT NULL,
  crosswalk_id TEXT NOT NULL,
  pedestrians BIGINT NOT NULL,
  vehicles BIGINT NOT NULL,
  crossings BIGINT NOT NULL,
  PRIMARY KEY (rsu_id, camera, bucket_unix_ms, crosswalk_id)
);
CREATE TABLE IF NOT EXISTS cameras (
  rsu_id TEXT NOT NULL,
  camera TEXT NOT NULL,
  updated_unix_ms BIGINT NOT NULL,
  width_px BIGINT NOT NULL,
  height_px BIGINT NOT NULL,
  image_jpeg BYTEA,
  px_to_m TEXT,
  site_json TEXT NOT NULL,
  PRIMARY KEY (rsu_id, camera)
);
)SQL";

namespace {

constexpr int kSchemaVersion = 1;
// pg_advisory_xact_lock key of the schema creation ("p2cws" in ASCII).
constexpr const char* kSchemaLockKey = "482640262003";
constexpr const char* kInsertName = "p2cws_insert_conflict";
constexpr int kColumns = 22;
// The columns in docs/ANALYTICS.md's order, $1 .. $22.
constexpr const char* kInsertSql =
    "INSERT INTO conflicts (rsu_id, conflict_id, camera, crosswalk_id, lane_id, maneuver, "
    "pedestrian_id, vehicle_id, vehicle_source, vehicle_class, start_unix_ms, end_unix_ms, "
    "max_level, min_ttc_s, pet_s, min_distance_m, vehicle_speed_mps, pedestrian_speed_mps, "
    "p_cross_max, point_x_m, point_y_m, clip) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, "
    "$11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22) "
    "ON CONFLICT (rsu_id, conflict_id) DO NOTHING";

struct ResultClear {
  void operator()(PGresult* r) const { PQclear(r); }
};
using Result = std::unique_ptr<PGresult, ResultClear>;

std::string Trim(const char* s) {
  std::string m = s != nullptr ? s : "";
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  return m;
}

// Whether a failed statement means "the server is away" (retry the batch later) rather than
// "this record is refused": the connection broke, or SQLSTATE class 08 (connection exception),
// 57 (operator intervention: shutdown, cannot connect now), 53 (insufficient resources: disk
// full, too many connections), 40 (transaction rollback: deadlock, serialization).
bool Unavailable(PGconn* conn, const PGresult* r) {
  if (PQstatus(conn) == CONNECTION_BAD) return true;
  const char* state = r != nullptr ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  if (state == nullptr) return true;  // no server answer at all
  const std::string cls(state, 2);
  return cls == "08" || cls == "57" || cls == "53" || cls == "40";
}

std::string Fmt(int64_t v) { return std::to_string(v); }
std::string Fmt(double v) {
  std::array<char, 32> buf{};
  // Shortest text that reads back as the same double (PostgreSQL's float8in is exact).
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

// The 22 parameters of one record, text format; nullopt is SQL NULL.
std::array<std::optional<std::string>, kColumns> Params(const analytics::ConflictRecord& r) {
  auto opt_d = [](const std::optional<double>& v) -> std::optional<std::string> {
    if (!v) return std::nullopt;
    return Fmt(*v);
  };
  return {r.rsu_id,
          Fmt(static_cast<int64_t>(r.conflict_id)),
          r.camera,
          r.crosswalk_id,
          r.lane_id,
          r.maneuver,
          Fmt(r.pedestrian_id),
          Fmt(r.vehicle_id),
          r.vehicle_source,
          r.vehicle_class,
          Fmt(r.start_unix_ms),
          Fmt(r.end_unix_ms),
          std::string(core::LevelName(r.max_level)),
          opt_d(r.min_ttc_s),
          opt_d(r.pet_s),
          opt_d(r.min_distance_m),
          opt_d(r.vehicle_speed_mps),
          opt_d(r.pedestrian_speed_mps),
          opt_d(r.p_cross_max),
          opt_d(r.point_x_m),
          opt_d(r.point_y_m),
          r.clip};
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::string RedactUri(const std::string& uri) {
  // postgresql://user:secret@host -> postgresql://user:***@host; password=secret -> ***.
  static const std::regex url_pw(R"(^([a-z]+://[^:/@]*):[^@]*@)");
  static const std::regex kv_pw(R"((password\s*=\s*)('[^']*'|\S+))");
  return std::regex_replace(std::regex_replace(uri, url_pw, "$1:***@"), kv_pw, "$1***");
}

void PgConflictStore::ConnCloser::operator()(pg_conn* c) const { PQfinish(c); }

PgConflictStore::PgConflictStore(std::string uri) : uri_(std::move(uri)) {}
PgConflictStore::~PgConflictStore() = default;

bool PgConflictStore::connected() const {
  return conn_ != nullptr && PQstatus(conn_.get()) == CONNECTION_OK;
}

void PgConflictStore::Disconnect() { conn_.reset(); }

void PgConflictStore::Connect() {
  conn_.reset();
  // Our defaults first; whatever the URI says overrides them (expand_dbname). Keepalives and a
  // TCP user timeout make a silently vanished server an error within ~30 s, not a hang.
  const char* keys[] = {"connect_timeout",  "keepalives_idle",  "keepalives_interval",
                        "keepalives_count", "tcp_user_timeout", "application_name",
                        "client_encoding",  "dbname",           nullptr};
  const char* values[] = {"5",    "10",         "5",    "3", "30000", "p2cws-collect",
                          "UTF8", uri_.c_str(), nullptr};
  std::unique_ptr<pg_conn, ConnCloser> conn(PQconnectdbParams(keys, values, /*expand_dbname=*/1));
  if (conn == nullptr || PQstatus(conn.get()) != CONNECTION_OK) {
    throw PgUnavailable("PostgreSQL " + RedactUri(uri_) + ": cannot connect (" +
                        Trim(conn != nullptr ? PQerrorMessage(conn.get()) : "out of memory") + ")");
  }
  PGconn* c = conn.get();
  auto fail = [&](const PGresult* r, const std::string& doing) {
    const std::string msg =
        "PostgreSQL " + RedactUri(uri_) + ": " + doing + ": " + Trim(PQerrorMessage(c));
    if (Unavailable(c, r)) throw PgUnavailable(msg);
    throw core::Error(msg);
  };
  auto exec = [&](const std::string& sql, const std::string& doing) {
    Result r(PQexec(c, sql.c_str()));
    const auto st = PQresultStatus(r.get());
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
      Result rollback(PQexec(c, "ROLLBACK"));
      fail(r.get(), doing);
    }
    return r;
  };
  // Suppress the server's NOTICEs ("relation already exists, skipping") on stderr.
  PQsetNoticeProcessor(
      c, [](void*, const char*) {}, nullptr);
  exec("BEGIN", "starting the schema transaction");
  exec(std::string("SELECT pg_advisory_xact_lock(") + kSchemaLockKey + ")", "locking the schema");
  exec(kPostgresSchema, "creating the schema");
  exec("INSERT INTO schema_version SELECT " + std::to_string(kSchemaVersion) + ", " +
           std::to_string(NowUnixMs()) + " WHERE NOT EXISTS (SELECT 1 FROM schema_version)",
       "writing schema_version");
  Result v = exec("SELECT MAX(version) FROM schema_version", "reading schema_version");
  exec("COMMIT", "committing the schema");
  const long long version = std::atoll(PQgetvalue(v.get(), 0, 0));
  if (version != kSchemaVersion) {
    throw core::Error("PostgreSQL " + RedactUri(uri_) + ": schema version " +
                      std::to_string(version) + ", this p2cws writes version " +
                      std::to_string(kSchemaVersion) + " (docs/ANALYTICS.md)");
  }
  Result p(PQprepare(c, kInsertName, kInsertSql, kColumns, nullptr));
  if (PQresultStatus(p.get()) != PGRES_COMMAND_OK) fail(p.get(), "preparing the insert");
  conn_ = std::move(conn);
}

namespace {

// One prepared insert; nullptr result is possible (out of memory / connection gone).
Result ExecInsert(PGconn* c, const analytics::ConflictRecord& record) {
  const auto params = Params(record);
  std::array<const char*, kColumns> values{};
  for (int i = 0; i < kColumns; ++i) values[i] = params[i] ? params[i]->c_str() : nullptr;
  return Result(
      PQexecPrepared(c, kInsertName, kColumns, values.data(), nullptr, nullptr, /*text=*/0));
}

}  // namespace

InsertResult PgConflictStore::Insert(const std::vector<analytics::ConflictRecord>& records) {
  if (!connected()) throw PgUnavailable("PostgreSQL " + RedactUri(uri_) + ": not connected");
  PGconn* c = conn_.get();
  auto unavailable = [&](const std::string& doing) {
    const std::string msg =
        "PostgreSQL " + RedactUri(uri_) + ": " + doing + ": " + Trim(PQerrorMessage(c));
    conn_.reset();
    return PgUnavailable(msg);
  };
  Result begin(PQexec(c, "BEGIN"));
  if (PQresultStatus(begin.get()) != PGRES_COMMAND_OK) throw unavailable("BEGIN");
  InsertResult out;
  for (const auto& record : records) {
    Result r = ExecInsert(c, record);
    if (PQresultStatus(r.get()) == PGRES_COMMAND_OK) {
      (std::string(PQcmdTuples(r.get())) == "1" ? out.stored : out.duplicates) += 1;
      continue;
    }
    if (Unavailable(c, r.get())) throw unavailable("inserting");
    // A record the server refuses: undo the batch and go one by one, so the others are kept.
    Result rollback(PQexec(c, "ROLLBACK"));
    if (PQresultStatus(rollback.get()) != PGRES_COMMAND_OK) throw unavailable("ROLLBACK");
    return InsertEach(records);
  }
  Result commit(PQexec(c, "COMMIT"));
  if (PQresultStatus(commit.get()) != PGRES_COMMAND_OK) throw unavailable("COMMIT");
  return out;
}

InsertResult PgConflictStore::InsertEach(const std::vector<analytics::ConflictRecord>& records) {
  PGconn* c = conn_.get();
  auto unavailable = [&](const std::string& doing) {
    const std::string msg =
        "PostgreSQL " + RedactUri(uri_) + ": " + doing + ": " + Trim(PQerrorMessage(c));
    conn_.reset();
    return PgUnavailable(msg);
  };
  auto ok = [](const Result& r) { return PQresultStatus(r.get()) == PGRES_COMMAND_OK; };
  if (!ok(Result(PQexec(c, "BEGIN")))) throw unavailable("BEGIN");
  InsertResult out;
  for (size_t i = 0; i < records.size(); ++i) {
    if (!ok(Result(PQexec(c, "SAVEPOINT one")))) throw unavailable("SAVEPOINT");
    Result r = ExecInsert(c, records[i]);
    if (ok(r)) {
      (std::string(PQcmdTuples(r.get())) == "1" ? out.stored : out.duplicates) += 1;
      if (!ok(Result(PQexec(c, "RELEASE SAVEPOINT one")))) throw unavailable("RELEASE");
      continue;
    }
    if (Unavailable(c, r.get())) throw unavailable("inserting");
    out.refused.emplace_back(i, Trim(PQresultErrorMessage(r.get())));
    if (!ok(Result(PQexec(c, "ROLLBACK TO SAVEPOINT one")))) throw unavailable("ROLLBACK TO");
  }
  if (!ok(Result(PQexec(c, "COMMIT")))) throw unavailable("COMMIT");
  return out;
}

}  // namespace p2cws::collect
