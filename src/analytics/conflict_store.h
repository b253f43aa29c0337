// ConflictStore — the conflict record on disk: SQLite (docs/ANALYTICS.md, schema and
// migrations), written by a thread of its own from a bounded queue so that the pipeline never
// waits for the disk.
//
// Contract
//   Inputs : StoreOptions; Put() of finished conflicts, count rows and camera rows from any
//            thread (never blocks on I/O; false when the queue is full: the item is dropped and
//            counted).
//   Outputs: the database file (WAL mode, synchronous=NORMAL: a kill loses at most the last
//            transaction; the conflicts still open were never handed over), retention applied
//            at Open() and every maintenance_period_s.
//   Errors : Open() throws core::Error naming the file for one that cannot be opened or
//            created, that is not SQLite, or whose schema is newer than this build's. Write
//            failures later are counted and logged (throttled), never thrown.
//   Values : text over max_text_bytes is cut (counted), non-finite numbers are stored as NULL
//            (counted); every value is bound, never spliced into SQL.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "analytics/conflict_record.h"

struct sqlite3;

namespace p2cws::analytics {

constexpr int kSchemaVersion = 1;

struct StoreOptions {
  std::string path;
  bool truncate = false;         // start from an empty file (`p2cws run` into its --out)
  int retention_days = 0;        // 0: keep everything
  double max_megabytes = 0;      // 0: no cap
  size_t queue_capacity = 4096;  // queued items (a conflict with its samples is one)
  size_t max_text_bytes = 256;
  double maintenance_period_s = 600;
  std::function<int64_t()> now_unix_ms;  // default: the wall clock
};

struct StoreStats {
  int64_t conflicts_written = 0, samples_written = 0, count_rows_written = 0;
  int64_t cameras_written = 0;
  int64_t dropped_queue_full = 0;
  int64_t write_errors = 0;
  int64_t deleted_by_age = 0, deleted_by_size = 0;  // conflicts
  int64_t texts_cut = 0, non_finite_to_null = 0;
  int64_t clips_cleared = 0;  // rows whose clip was set to NULL (ClearClip)
};

class ConflictStore {
 public:
  static std::unique_ptr<ConflictStore> Open(const StoreOptions& options);
  ~ConflictStore();
  ConflictStore(const ConflictStore&) = delete;
  ConflictStore& operator=(const ConflictStore&) = delete;

  bool Put(FinishedConflict conflict);
  bool Put(std::vector<CountRow> rows);
  bool Put(CameraRow camera);
  // Sets the conflict's `clip` to NULL (its file was deleted: the clips' size cap, a clip
  // dropped after its row was written). Queued behind what was put before, so it applies to a
  // row put earlier from any thread; a row not (yet) there is left alone.
  bool ClearClip(const std::string& rsu_id, uint64_t conflict_id);
  // Waits until everything queued so far is written (and committed).
  void Flush();
  // Runs retention now on the writer thread and waits for it.
  void Maintain();
  // Writes what is queued, stops the thread, closes the file. Idempotent.
  void Close();
  StoreStats Stats() const;
  const std::string& Path() const { return options_.path; }
  // The largest conflict id stored for `rsu_id` (0: none); read at Open().
  uint64_t MaxConflictId(const std::string& rsu_id) const;

  // The schema version of an SQLite file (0: no schema_version table). Throws core::Error.
  static int SchemaVersionOf(const std::string& path);

 private:
  struct MaintainRequest {};
  struct ClearClipRequest {
    std::string rsu_id;
    uint64_t conflict_id = 0;
  };
  using Item = std::variant<FinishedConflict, std::vector<CountRow>, CameraRow, MaintainRequest,
                            ClearClipRequest>;
  explicit ConflictStore(StoreOptions options) : options_(std::move(options)) {}
  bool Enqueue(Item item, bool force);
  void Loop();
  void WriteBatch(std::deque<Item>& batch);
  void WriteConflict(const FinishedConflict& c);
  void WriteCounts(const std::vector<CountRow>& rows);
  void WriteCamera(const CameraRow& c);
  void WriteClearClip(const ClearClipRequest& c);
  void ApplyRetention();
  int64_t Now() const;
  void LogError(const std::string& what);

  StoreOptions options_;
  sqlite3* db_ = nullptr;
  std::thread thread_;
  mutable std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  std::deque<Item> queue_;
  uint64_t enqueued_ = 0, written_ = 0;  // items (under mu_)
  bool stop_ = false, closed_ = false, finished_ = false;
  int64_t last_maintenance_steady_ms_ = 0;
  StoreStats stats_;  // under mu_
  std::atomic<int64_t> last_error_log_ms_{0};
  std::map<std::string, uint64_t> max_ids_;  // at Open()
};

}  // namespace p2cws::analytics
