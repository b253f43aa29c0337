// Runner — the one way frames travel (docs/ARCHITECTURE.md, "The runner"):
//
//   VideoSource ─▶ Runtime: capture ─▶ worker (Pipeline, or DetectAhead on two threads) ─▶
//   publisher
//                                                                          └─▶ sinks, in frame
//                                                                          order
//
// `p2cws run` and `p2cws serve` are two configurations of it: offline (every frame, nothing
// dropped: files, the golden replay) or live (the newest frame: cameras), with their own sinks
// (runner/sinks.h: frames.jsonl, features.csv, events.jsonl, the annotated video, V2X; the
// service adds MQTT and the dashboard). What both need exists here once:
//   * time: every frame keeps `t_us` on the source's clock and gets `unix_us` (live: the wall
//     clock at its arrival; offline: `offline_unix_start_us` + t_us, a file has no wall clock);
//   * OBU reports: a recorded file is replayed by source time into the validator just before
//     each frame is finished, moved onto the validator's clock (UNIX time when live);
//   * per-frame timing (frame-to-decision, each stage's share), the counters and the summary
//     (RunSummary), and the end of a run: every sink's Close() after the last frame (the V2X
//     sink terminates what is still broadcast).
//
// Contract
//   Inputs : RunnerConfig; sinks (not owned, must outlive the runner); a vehicle report
//            validator (not owned; may be null) that the pipeline's warning stage reads.
//   Outputs: sinks' Write() for every processed frame on the publisher thread; Summary().
//   Errors : offline, Start() throws core::Error for a source that cannot be opened, a site
//            whose image size is not the source's, a bad pipeline config or model. Live, Start()
//            returns at once and the camera is opened on a thread of the runner's, retried with
//            backoff for as long as it takes (Problems() says why it is not open); what fails
//            after it opened is thrown by CheckStart(). Per-frame failures are counted (stages,
//            decode, sinks, frames whose size is not the site's), never fatal.
//   Threads: Start / WaitFor / Stop / Finish / Summary from one thread; Stats(),
//            PipelineStatsNow() and Progressing() from any.
#pragma once

#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "io/privacy.h"
#include "io/vehicle_report.h"
#include "io/video_source.h"
#include "pipeline/pipeline.h"
#include "runner/runtime.h"

namespace p2cws::pipeline {
class DetectAhead;
}

namespace p2cws::runner {

// 2026-01-01T00:00:00Z: offline runs get realistic, reproducible UNIX (and V2X) times.
constexpr int64_t kDefaultOfflineUnixStartUs = 1767225600000000;

struct RunnerConfig {
  io::VideoSourceConfig source;
  bool pipeline_enabled = true;  // false: frames straight to the sinks (camera calibration)
  // The pipeline's config; the runner sets source_fps (from the source) and live (= runtime.live)
  // and, live, reports_unix_time.
  pipeline::PipelineConfig pipeline;
  RuntimeConfig runtime;  // live / offline, queue size, max_frames
  // 2: the next frame's detection (and a share of the pose crops) on a second thread
  // (pipeline/detect_ahead.h); 1: Pipeline::Process() on the worker alone. Same results.
  int pipeline_threads = 2;
  // Recorded OBU reports (JSON Lines, io/vehicle_report.h) replayed by source time; needs the
  // warning stage (a site with a ground plane) and a validator. Bad lines are counted, skipped.
  std::string vehicle_reports_file;
  int64_t offline_unix_start_us = kDefaultOfflineUnixStartUs;
};

// What a sink is told about the run before its first frame.
struct RunInfo {
  std::string input;  // the source's URI
  int width_px = 0, height_px = 0;
  double fps = 0;
  int64_t frame_count = -1;  // -1 when unknown (streams)
  std::shared_ptr<const site::Site> site;
  const pipeline::Pipeline* pipeline = nullptr;  // null when the pipeline is disabled
  bool live = false;
  // What every image output does to faces (io/privacy.h): the pipeline config's `privacy:`.
  io::PrivacyConfig privacy;
};

// The end of a run, for Close(): the last frame's times (0 when there was none) and now.
struct RunEnd {
  int64_t last_t_us = 0, last_unix_us = 0;
  int64_t now_unix_us = 0;
  bool live = false;
};

class Sink {
 public:
  virtual ~Sink() = default;
  // Before the first frame (on the caller's thread); may throw core::Error (cannot open a file).
  virtual void Open(const RunInfo& info) {}
  // Every processed frame, in order, on the publisher thread. A throw is counted and logged.
  virtual void Write(const ProcessedFrame& p) = 0;
  // After the last Write(), on the caller's thread.
  virtual void Close(const RunEnd& end) {}
  // Adds this sink's part to the summary (after Close()).
  virtual void Summarise(nlohmann::json* summary) const {}
};

// `progress(done, total, fps)` after every frame (total -1 when unknown), publisher thread.
using RunProgress = std::function<void(int64_t, int64_t, double)>;

class Runner {
 public:
  static std::unique_ptr<Runner> Start(const RunnerConfig& config,
                                       io::VehicleReportValidator* reports,
                                       std::vector<Sink*> sinks, RunProgress progress = {});
  ~Runner();

  // Waits at most `seconds`; true when the source has ended and every frame was published.
  bool WaitFor(double seconds) const;
  // Live: throws what made the start fail after the camera opened (a site whose image size is
  // not the camera's, a model that cannot load); nothing while it is still connecting.
  void CheckStart() const;
  // Stops the source and the threads (what they hold is finished and published), then closes
  // the sinks. Idempotent.
  void Stop();
  // Waits for the source to end, then Stop().
  void Finish();

  // Before the camera opens: zeros, source state kReconnecting.
  RuntimeStats Stats() const;
  bool Progressing(double within_s) const;
  io::VideoSourceStats SourceStats() const;
  // What makes the unit degraded now: the camera not (yet) open and why, frames of another size
  // than the site's in the last 2 s. Empty when all is well.
  std::vector<std::string> Problems() const;
  // A copy of the pipeline's counters, updated after each frame (default-constructed without a
  // pipeline).
  pipeline::PipelineStats PipelineStatsNow() const;
  // The pipeline (null before the camera opened or when disabled) and what the sinks were told
  // (valid once started).
  const pipeline::Pipeline* Pipeline() const { return Started() ? pipeline_.get() : nullptr; }
  const RunInfo& Info() const { return info_; }
  // The source's image size once it is open (width, height); nullopt before.
  std::optional<std::pair<int, int>> CameraSize() const;

  // The run's summary (summary.json, docs/OUTPUTS.md): frames, time, per-stage timings and
  // failures, counters, warnings, vehicle reports; then each sink's part. After Stop().
  nlohmann::json Summary() const;

 private:
  Runner() = default;
  void LoadReplay();
  void OpenLoop();                                      // live: open the camera, then Begin()
  void Begin(std::unique_ptr<io::VideoSource> source);  // pipeline, sinks, threads
  Runtime* Started() const;                             // null until Begin() is done
  bool RightSize(const core::Frame& f);  // false: counted, logged (throttled), to be skipped
  // The worker's steps: one frame at a time (Process, or no pipeline) or DetectAhead.
  StagedProcess MakeStaged();
  core::Frame Stamp(core::Frame f) const;
  void FeedReports(const core::Frame& f);
  ProcessedFrame Timed(core::Frame frame, core::FrameResult result, int64_t start_steady_us,
                       const std::array<double, pipeline::kNumStages>& before);
  void Count(const ProcessedFrame& p);

  RunnerConfig config_;
  RunInfo info_;
  io::VehicleReportValidator* reports_ = nullptr;
  std::vector<Sink*> sinks_;
  RunProgress progress_;
  std::unique_ptr<pipeline::Pipeline> pipeline_;
  std::unique_ptr<pipeline::DetectAhead> ahead_;
  std::unique_ptr<io::VehicleReportReplay> replay_;
  int64_t report_lines_rejected_ = 0;
  std::unique_ptr<Runtime> runtime_;  // set once by Begin() (start_mu_)
  std::thread starter_;               // live: OpenLoop()
  std::atomic<bool> stop_requested_{false};
  mutable std::mutex start_mu_;
  mutable std::condition_variable start_cv_;
  std::string camera_problem_;  // why the camera is not open yet
  std::exception_ptr fatal_;    // what ended the live start
  std::atomic<int64_t> wrong_size_frames_{0};
  std::atomic<int64_t> last_wrong_size_steady_us_{0};
  std::string wrong_size_problem_;
  int64_t wall_origin_us_ = 0, steady_origin_us_ = 0;
  int64_t start_steady_us_ = 0;
  double wall_s_ = 0;
  bool stopped_ = false;

  mutable std::mutex stats_mu_;
  pipeline::PipelineStats pstats_;

  // Publisher-thread counters (read after Stop()).
  struct Counters;
  std::unique_ptr<Counters> counters_;
};

}  // namespace p2cws::runner
