// ConflictSink — the runner's sink for the conflict record (docs/ANALYTICS.md): the
// ConflictRecorder on the publisher thread (cheap: a few map look-ups per frame), the
// ConflictStore's own thread for SQLite. Shared by `p2cws run` (DIR/conflicts.sqlite, started
// empty) and `p2cws serve` (`analytics.db`, kept across restarts).
//
// Each conflict that ends is handed to `on_conflict` (serve: MQTT `<prefix>/conflicts`) and to
// the store. At Close() the conflicts still open end at the last frame's time (offline) or now
// (live), and the current 15-minute interval is written.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "analytics/conflict_record.h"
#include "analytics/conflict_recorder.h"
#include "analytics/conflict_store.h"
#include "runner/runner.h"

namespace p2cws::runner {

struct ConflictSinkOptions {
  analytics::StoreOptions store;
  std::string rsu_id = "offline";
  std::string camera = "main";
  // Called on the publisher thread for each conflict that ended; must not block.
  std::function<void(const analytics::ConflictRecord&)> on_conflict;
};

class ConflictSink : public Sink {
 public:
  explicit ConflictSink(ConflictSinkOptions options);
  ~ConflictSink() override;
  // Opens (or creates) the store: a core::Error names the file. Before the runner starts when
  // the conflict ids must continue the store's (serve), else in Open().
  void OpenStore();
  uint64_t MaxStoredConflictId() const;
  void Open(const RunInfo& info) override;
  void Write(const ProcessedFrame& p) override;
  void Close(const RunEnd& end) override;
  void Summarise(nlohmann::json* summary) const override;

 private:
  void Hand(analytics::RecorderOutput& out);

  ConflictSinkOptions options_;
  std::unique_ptr<analytics::ConflictStore> store_;
  std::unique_ptr<analytics::ConflictRecorder> recorder_;
  RunInfo info_;
  bool camera_written_ = false;
  analytics::StoreStats final_stats_;
  analytics::RecorderStats recorder_stats_;
  int64_t open_at_end_ = 0;
};

}  // namespace p2cws::runner
