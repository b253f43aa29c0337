// LoadPostgres: the report's reader of the city database (docs/ANALYTICS.md, "City database").
#include <libpq-fe.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <regex>
#include <tuple>

#include "core/error.h"
#include "report/load.h"

namespace p2cws::report {
namespace {

struct ConnCloser {
  void operator()(PGconn* c) const { PQfinish(c); }
};
struct ResultClear {
  void operator()(PGresult* r) const { PQclear(r); }
};
using Conn = std::unique_ptr<PGconn, ConnCloser>;
using Result = std::unique_ptr<PGresult, ResultClear>;

// The URI as messages show it: a password becomes "***".
std::string Redacted(const std::string& uri) {
  static const std::regex url_pw(R"(^([a-z]+://[^:/@]*):[^@]*@)");
  static const std::regex kv_pw(R"((password\s*=\s*)('[^']*'|\S+))");
  return std::regex_replace(std::regex_replace(uri, url_pw, "$1:***@"), kv_pw, "$1***");
}

std::string Trim(const char* s) {
  std::string m = s != nullptr ? s : "";
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  return m;
}

class Reader {
 public:
  Reader(PGconn* c, std::string name) : c_(c), name_(std::move(name)) {}

  // Runs `sql` (SQLite placeholders) with `params`; throws naming the database.
  Result Query(const char* sql, const std::vector<std::string>& params) {
    const std::string pg = PostgreSQLQuery(sql);
    std::vector<const char*> values;
    values.reserve(params.size());
    for (const auto& p : params) values.push_back(p.c_str());
    Result r(PQexecParams(c_, pg.c_str(), static_cast<int>(values.size()), nullptr, values.data(),
                          nullptr, nullptr, /*text=*/0));
    if (PQresultStatus(r.get()) != PGRES_TUPLES_OK && PQresultStatus(r.get()) != PGRES_COMMAND_OK) {
      const char* state = PQresultErrorField(r.get(), PG_DIAG_SQLSTATE);
      const std::string msg = Trim(PQresultErrorMessage(r.get()));
      // 42P01 undefined_table, 42703 undefined_column.
      if (state != nullptr && (std::string(state) == "42P01" || std::string(state) == "42703")) {
        throw core::Error(name_ + ": not a P2CWS conflict database of schema version " +
                          std::to_string(kSchemaVersion) + " (" + msg +
                          "; docs/ANALYTICS.md lists the tables)");
      }
      throw core::Error(name_ + ": reading: " + msg);
    }
    return r;
  }

 private:
  PGconn* c_;
  std::string name_;
};

bool Null(const PGresult* r, int row, int col) { return PQgetisnull(r, row, col) != 0; }
std::string Text(const PGresult* r, int row, int col) { return PQgetvalue(r, row, col); }
std::optional<std::string> OptText(const PGresult* r, int row, int col) {
  if (Null(r, row, col)) return std::nullopt;
  return Text(r, row, col);
}
int64_t Int(const PGresult* r, int row, int col) {
  return std::strtoll(PQgetvalue(r, row, col), nullptr, 10);
}
// float8out gives the shortest exact text (extra_float_digits >= 1, PostgreSQL 12+).
std::optional<double> OptReal(const PGresult* r, int row, int col) {
  if (Null(r, row, col)) return std::nullopt;
  return std::strtod(PQgetvalue(r, row, col), nullptr);
}

}  // namespace

std::string PostgreSQLQuery(const std::string& sql) {
  std::string out;
  out.reserve(sql.size());
  for (size_t i = 0; i < sql.size(); ++i) {
    const bool numbered =
        sql[i] == '?' && i + 1 < sql.size() && sql[i + 1] >= '0' && sql[i + 1] <= '9';
    out += numbered ? '$' : sql[i];
  }
  return out;
}

ConflictData LoadPostgres(const std::string& uri, const TimeRange& range) {
  const std::string name = "--postgres " + Redacted(uri);
  const char* keys[] = {"connect_timeout", "application_name", "client_encoding", "dbname",
                        nullptr};
  const char* values[] = {"10", "p2cws-report", "UTF8", uri.c_str(), nullptr};
  Conn conn(PQconnectdbParams(keys, values, /*expand_dbname=*/1));
  if (conn == nullptr || PQstatus(conn.get()) != CONNECTION_OK) {
    throw core::Error(name + ": cannot connect (" +
                      Trim(conn != nullptr ? PQerrorMessage(conn.get()) : "out of memory") + ")");
  }
  Reader db(conn.get(), name);
  // One snapshot for the four queries, and never a write (the report changes nothing).
  db.Query("BEGIN TRANSACTION ISOLATION LEVEL REPEATABLE READ READ ONLY", {});
  {
    const Result v = db.Query(kSchemaVersionQuery, {});
    if (PQntuples(v.get()) != 1 || Null(v.get(), 0, 0)) {
      throw core::Error(name +
                        ": schema_version is empty (not a finished P2CWS conflict database)");
    }
    const int64_t version = Int(v.get(), 0, 0);
    if (version != kSchemaVersion) {
      throw core::Error(name + ": schema version " + std::to_string(version) +
                        ", this p2cws reads version " + std::to_string(kSchemaVersion) +
                        " (docs/ANALYTICS.md)");
    }
  }
  const std::vector<std::string> bounds = {std::to_string(range.from_unix_ms),
                                           std::to_string(range.to_unix_ms)};
  ConflictData data;
  data.sources.push_back(Redacted(uri));
  {
    const Result res = db.Query(kConflictsQuery, bounds);
    const PGresult* q = res.get();
    for (int i = 0; i < PQntuples(q); ++i) {
      ConflictRow r;
      r.rsu_id = Text(q, i, 0);
      r.conflict_id = Int(q, i, 1);
      r.camera = Text(q, i, 2);
      r.crosswalk_id = OptText(q, i, 3);
      r.lane_id = OptText(q, i, 4);
      r.maneuver = Text(q, i, 5);
      r.pedestrian_id = Int(q, i, 6);
      r.vehicle_id = Int(q, i, 7);
      r.vehicle_source = Text(q, i, 8);
      r.vehicle_class = Text(q, i, 9);
      r.start_unix_ms = Int(q, i, 10);
      r.end_unix_ms = Int(q, i, 11);
      r.max_level = Text(q, i, 12);
      r.min_ttc_s = OptReal(q, i, 13);
      r.pet_s = OptReal(q, i, 14);
      r.min_distance_m = OptReal(q, i, 15);
      r.vehicle_speed_mps = OptReal(q, i, 16);
      r.pedestrian_speed_mps = OptReal(q, i, 17);
      r.p_cross_max = OptReal(q, i, 18);
      r.point_x_m = OptReal(q, i, 19);
      r.point_y_m = OptReal(q, i, 20);
      r.clip = OptText(q, i, 21);
      r.source = data.sources.front();
      data.conflicts.push_back(std::move(r));
    }
  }
  {
    const Result res = db.Query(kCountsQuery, bounds);
    const PGresult* q = res.get();
    for (int i = 0; i < PQntuples(q); ++i) {
      data.counts.push_back({Text(q, i, 0), Text(q, i, 1), Int(q, i, 2), Text(q, i, 3),
                             Int(q, i, 4), Int(q, i, 5), Int(q, i, 6)});
    }
  }
  {
    const Result res = db.Query(kCamerasQuery, {});
    const PGresult* q = res.get();
    for (int i = 0; i < PQntuples(q); ++i) {
      CameraRow c;
      c.rsu_id = Text(q, i, 0);
      c.camera = Text(q, i, 1);
      c.updated_unix_ms = Int(q, i, 2);
      c.width_px = static_cast<int>(Int(q, i, 3));
      c.height_px = static_cast<int>(Int(q, i, 4));
      if (!Null(q, i, 5)) {
        // Text format: bytea arrives hex-escaped ("\x..."); PQunescapeBytea decodes it.
        size_t n = 0;
        unsigned char* bytes =
            PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(q, i, 5)), &n);
        if (bytes == nullptr) throw core::Error(name + ": cameras.image_jpeg: cannot decode");
        c.image_jpeg.assign(bytes, bytes + n);
        PQfreemem(bytes);
      }
      c.px_to_m = OptText(q, i, 6);
      c.site_json = Text(q, i, 7);
      c.source = data.sources.front();
      data.cameras.push_back(std::move(c));
    }
  }
  db.Query("COMMIT", {});
  // SQLite's order (bytes), whatever the database's collation.
  std::sort(data.conflicts.begin(), data.conflicts.end(), [](const auto& a, const auto& b) {
    return std::tie(a.start_unix_ms, a.rsu_id, a.conflict_id) <
           std::tie(b.start_unix_ms, b.rsu_id, b.conflict_id);
  });
  std::sort(data.counts.begin(), data.counts.end(), [](const auto& a, const auto& b) {
    return std::tie(a.bucket_unix_ms, a.rsu_id, a.camera, a.crosswalk_id) <
           std::tie(b.bucket_unix_ms, b.rsu_id, b.camera, b.crosswalk_id);
  });
  std::sort(data.cameras.begin(), data.cameras.end(), [](const auto& a, const auto& b) {
    return std::tie(a.rsu_id, a.camera) < std::tie(b.rsu_id, b.camera);
  });
  return data;
}

}  // namespace p2cws::report
