// The city's conflict database in PostgreSQL (libpq): the schema of docs/ANALYTICS.md with the
// column types mapped (INTEGER -> BIGINT, REAL -> DOUBLE PRECISION, TEXT -> TEXT, BLOB -> BYTEA),
// created when missing, and idempotent inserts of conflict records.
//
//   Input:  a libpq connection URI / conninfo; batches of analytics::ConflictRecord.
//   Output: rows in `conflicts`, one per (rsu_id, conflict_id): INSERT ... ON CONFLICT
//           (rsu_id, conflict_id) DO NOTHING, every value a bound parameter (never spliced into
//           SQL). A record whose key is already there is a duplicate (a QoS 1 re-delivery).
//   Errors: PgUnavailable when the server cannot be reached or the connection broke (nothing of
//           the batch is to be taken as stored: retry it after Connect()); core::Error for a
//           schema this code does not know (a newer version).
//
// One thread at a time.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "analytics/conflict_record.h"
#include "core/error.h"

struct pg_conn;

namespace p2cws::collect {

// The server is unreachable or the connection was lost (retry later).
class PgUnavailable : public core::Error {
 public:
  using core::Error::Error;
};

// The PostgreSQL schema (version 1), as CREATE ... IF NOT EXISTS statements.
extern const char* const kPostgresSchema;

// `uri` with any password replaced by "***" (for logs and messages).
std::string RedactUri(const std::string& uri);

struct InsertResult {
  size_t stored = 0;      // new rows
  size_t duplicates = 0;  // the key was already there (row left as it was)
  // Records the server refused (a data error, not a connection one): index in the batch and
  // the server's message. They are dropped, not retried.
  std::vector<std::pair<size_t, std::string>> refused;
};

class PgConflictStore {
 public:
  explicit PgConflictStore(std::string uri);
  ~PgConflictStore();
  PgConflictStore(const PgConflictStore&) = delete;
  PgConflictStore& operator=(const PgConflictStore&) = delete;

  // Connects, creates the schema if missing (under an advisory lock: two collectors starting
  // together do not race) and checks its version. PgUnavailable when the server cannot be
  // reached; core::Error when the database holds a newer schema.
  void Connect();
  void Disconnect();
  bool connected() const;

  // All records in one transaction. PgUnavailable: the connection broke, nothing is stored
  // (call Connect() and retry; stored rows of a commit whose answer was lost come back as
  // duplicates).
  InsertResult Insert(const std::vector<analytics::ConflictRecord>& records);

 private:
  // One record per savepoint, so that a refused one does not undo the others.
  InsertResult InsertEach(const std::vector<analytics::ConflictRecord>& records);

  std::string uri_;
  struct ConnCloser {
    void operator()(pg_conn* c) const;
  };
  std::unique_ptr<pg_conn, ConnCloser> conn_;
};

}  // namespace p2cws::collect
