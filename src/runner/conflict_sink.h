// ConflictSink — the runner's sink for the conflict record (docs/ANALYTICS.md): the
// ConflictRecorder on the publisher thread (cheap: a few map look-ups per frame), the
// ConflictStore's own thread for SQLite. Shared by `p2cws run` (DIR/conflicts.sqlite, started
// empty) and `p2cws serve` (`analytics.db`, kept across restarts).
//
// Each conflict that ends is handed to `on_conflict` (serve: MQTT `<prefix>/conflicts`) and to
// the store. At Close() the conflicts still open end at the last frame's time (offline) or now
// (live), and the current 15-minute interval is written.
//
// Clips (docs/ANALYTICS.md, "Clips and privacy"): with `clips.enabled`, every conflict that
// reaches `warning` gets <dir of the database>/clips/<name_prefix><conflict_id>.mp4, from pre_s
// before its first warning-level event to post_s after its cancel (io::ClipWriter: a ring of the
// frames on this thread, the encoding on the writer's). Its row's `clip` is that path relative to
// the database (`clips/...`) when the clip is still alive as the row is written; the file is
// complete up to post_s later (at Close(), with the frames there are). A clip dropped, failed or
// deleted by the size cap later has its row's `clip` set to NULL through the store (ClearClip).
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "analytics/conflict_record.h"
#include "analytics/conflict_recorder.h"
#include "analytics/conflict_store.h"
#include "io/clip_writer.h"
#include "runner/runner.h"

namespace p2cws::runner {

struct ConflictClipOptions {
  bool enabled = false;
  std::string name_prefix;         // serve: "<rsu_id>-"; run: ""
  double max_total_megabytes = 0;  // 0: no cap
  bool block_when_full = false;    // offline: the run waits for the writer, nothing dropped
  double ring_megabytes = 512;     // the frame ring's byte bound
  double pre_s = 5, post_s = 3;
};

struct ConflictSinkOptions {
  analytics::StoreOptions store;
  ConflictClipOptions clips;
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
  // The clip file name of a conflict ("<name_prefix><id>.mp4"), and back (nullopt: not one).
  std::string ClipName(uint64_t conflict_id) const;
  std::optional<uint64_t> ConflictOfClip(const std::string& name) const;

 private:
  void Hand(analytics::RecorderOutput& out);
  void ClipGone(const std::string& name);

  ConflictSinkOptions options_;
  std::unique_ptr<analytics::ConflictStore> store_;
  std::unique_ptr<analytics::ConflictRecorder> recorder_;
  RunInfo info_;
  bool camera_written_ = false;
  analytics::StoreStats final_stats_;
  analytics::RecorderStats recorder_stats_;
  int64_t open_at_end_ = 0;
  std::unique_ptr<io::ClipWriter> clips_;
  std::string clips_dir_;
  std::mutex clip_mu_;  // a row's clip decided and put, or cleared, one at a time
  io::ClipWriterStats clip_stats_;
};

}  // namespace p2cws::runner
