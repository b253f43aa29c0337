// Reading conflict databases (docs/ANALYTICS.md, schema version 1) into plain rows.
//
//   Input:  a database (an SQLite file, or a PostgreSQL URI) and a TimeRange [from, to).
//   Output: ConflictData: the conflicts whose start_unix_ms is in the range, the counts_15min
//           rows whose bucket_unix_ms is in it, and every cameras row (what the heatmaps draw on).
//   Errors: core::Error naming the file (or the URI, password hidden): not an SQLite file / no
//           server, no schema_version, a version other than 1, a missing table or column.
//
// A loader is a function (location, range) -> ConflictData; every loader runs the queries below
// (kConflictsQuery ...) so that the PostgreSQL one (LoadPostgres) gives the same rows. Several
// databases (two RSUs) are merged with Merge().
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "report/time_range.h"

namespace p2cws::report {

// One row of `conflicts` (every column), plus the database it came from.
struct ConflictRow {
  std::string rsu_id;
  int64_t conflict_id = 0;
  std::string camera;
  std::optional<std::string> crosswalk_id;  // nullopt: the point is on no crosswalk
  std::optional<std::string> lane_id;
  std::string maneuver;  // straight | left | right | unknown
  int64_t pedestrian_id = 0;
  int64_t vehicle_id = 0;
  std::string vehicle_source;
  std::string vehicle_class;
  int64_t start_unix_ms = 0;
  int64_t end_unix_ms = 0;
  std::string max_level;  // advisory | warning | imminent
  std::optional<double> min_ttc_s;
  std::optional<double> pet_s;
  std::optional<double> min_distance_m;
  std::optional<double> vehicle_speed_mps;
  std::optional<double> pedestrian_speed_mps;
  std::optional<double> p_cross_max;
  std::optional<double> point_x_m;  // site metres (ENU)
  std::optional<double> point_y_m;
  std::optional<std::string> clip;  // relative to the database's folder
  std::string source;               // the database (path or URI) the row was read from
};

// One row of `counts_15min`.
struct CountRow {
  std::string rsu_id;
  std::string camera;
  int64_t bucket_unix_ms = 0;  // start of the 15-minute interval
  std::string crosswalk_id;    // "": the whole camera view
  int64_t pedestrians = 0;
  int64_t vehicles = 0;
  int64_t crossings = 0;
};

// One row of `cameras`.
struct CameraRow {
  std::string rsu_id;
  std::string camera;
  int64_t updated_unix_ms = 0;
  int width_px = 0;
  int height_px = 0;
  std::vector<unsigned char> image_jpeg;  // empty: none
  std::optional<std::string> px_to_m;     // JSON 3x3 row-major; nullopt: none
  std::string site_json;                  // {"crosswalks": [{"id", "polygon_m"}], "lanes": [...]}
  std::string source;
};

struct ConflictData {
  std::vector<ConflictRow> conflicts;  // in start_unix_ms order after Merge()
  std::vector<CountRow> counts;
  std::vector<CameraRow> cameras;
  std::vector<std::string> sources;  // the databases read, in order
  int duplicates_dropped = 0;        // rows already read from an earlier database (same key)
};

using Loader = std::function<ConflictData(const std::string& location, const TimeRange& range)>;

// The queries every loader runs (?1 = from_unix_ms, ?2 = to_unix_ms); docs/ANALYTICS.md quotes
// them verbatim (a test holds the two equal).
extern const char* const kSchemaVersionQuery;
extern const char* const kConflictsQuery;
extern const char* const kCountsQuery;
extern const char* const kCamerasQuery;

// The schema version this reader understands.
constexpr int kSchemaVersion = 1;

// Opens `path` read-only (never creates or migrates it).
ConflictData LoadSqlite(const std::string& path, const TimeRange& range);

// The city database of `p2cws collect` (libpq URI or conninfo): the same four queries with
// PostgreSQL's placeholders ($1, $2 for ?1, ?2; PostgreSQLQuery()), in one read-only
// transaction (one snapshot), the rows re-sorted by bytes as SQLite orders them (PostgreSQL sorts
// text by the database's collation). ConflictRow::source is the URI with its password hidden.
ConflictData LoadPostgres(const std::string& uri, const TimeRange& range);

// `sql` with SQLite's numbered parameters ?N written as PostgreSQL's $N.
std::string PostgreSQLQuery(const std::string& sql);

// Appends `from` to `into`: a conflict already there (same rsu_id, conflict_id), a count row
// with the same key, or a camera with the same (rsu_id, camera) is dropped and counted (the same
// database given twice); for cameras the most recently updated row is kept. Conflicts stay in
// (start_unix_ms, rsu_id, conflict_id) order, counts in (bucket_unix_ms, rsu_id, camera,
// crosswalk_id) order.
void Merge(ConflictData& into, ConflictData from);

}  // namespace p2cws::report
