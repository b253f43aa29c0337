// Runtime — the live wrapper around the deterministic per-frame pipeline
// (docs/ARCHITECTURE.md): a capture thread, one worker, one publisher thread, bounded hand-offs.
//
//   capture thread ──newest-frame slot──▶ worker (process) ──bounded queue──▶ publisher (sinks)
//
// Contract
//   Inputs : an opened io::VideoSource (owned), a process function (normally
//            Pipeline::Process; tests pass a fake), sinks (MQTT, dashboard, writers) called on
//            the publisher thread in frame order.
//   Outputs: Stats(): frames in / processed / dropped, FPS, glass-to-result latency, source
//            state; Progressing() for the watchdog.
//   Errors : Start() throws core::Error on a bad config. A process function or sink that
//            throws on one frame is counted (failures) and the frame skipped; nothing escapes a
//            thread.
//   Modes  : live   — the capture thread never waits: a frame the worker has not taken when the
//                     next arrives is dropped (counted), so the service never falls behind;
//                     a full publish queue drops its oldest entry (counted).
//            offline — nothing is dropped: capture waits for the worker, the worker for the
//                     queue; results are exactly those of calling process() on every frame in
//                     order (files, tests).
//
// Staged  : Start(config, source, StagedProcess, sinks) instead of a process function: the
//            worker starts a frame (e.g. its detection on a second thread, DetectAhead) and
//            finishes the oldest started frame; with at most two started, it starts the next
//            frame while the one before is being detected, and finishes a frame as soon as it is
//            ready when no new frame has come (a slow camera adds no waiting). Live, a frame
//            still replaces the one in the slot while two are in the pipeline. `depth` 1: one
//            frame at a time (start, then finish).
//
// Example
//   (runner.h drives it for `p2cws run` and `p2cws serve`.)
//   auto rt = Runtime::Start(cfg, std::move(source),
//                            [&](const core::Frame& f) { return pipeline->Process(f); },
//                            {[&](const ProcessedFrame& p) { dashboard.Update(p); }});
//   rt->Wait();   // offline: until the file ends; live: until Stop()
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "core/types.h"
#include "io/video_source.h"

namespace p2cws::runner {

struct RuntimeConfig {
  bool live = true;              // see "Modes" above
  size_t publish_queue = 32;     // processed frames waiting for the sinks
  size_t latency_window = 1000;  // frames kept for the latency percentiles
  double fps_window_s = 5;       // FPS are measured over this trailing window
  int64_t max_frames = -1;       // stop after this many captured frames (< 0: no limit)
};

struct ProcessedFrame {
  core::Frame frame;  // the image is shared, not copied
  core::FrameResult result;
  int64_t start_steady_us = 0;   // when the worker started it (0: unknown)
  int64_t done_steady_us = 0;    // when process() returned
  std::vector<double> stage_ms;  // each pipeline stage's time on this frame (runner.h), ms
};

struct RuntimeStats {
  int64_t frames_in = 0;  // delivered by the source
  int64_t frames_processed = 0;
  int64_t dropped_capture = 0;   // live: replaced in the slot before the worker took them
  int64_t dropped_publish = 0;   // live: oldest entries pushed out of the full publish queue
  int64_t process_failures = 0;  // process() threw
  int64_t sink_failures = 0;     // a sink threw
  double fps_in = 0, fps_processed = 0;                               // over fps_window_s
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;  // arrival -> processed
  int64_t last_processed_steady_us = 0;
  io::SourceState source_state = io::SourceState::kOk;
  bool running = false;
};

// A process function in two parts (see "Staged" above). Called on the worker thread only,
// except `ready`, which the worker calls under the runtime's lock (it must not call back).
struct StagedProcess {
  std::function<void(core::Frame)> start;  // begin work on a frame
  std::function<size_t()> pending;         // started, not yet finished
  std::function<bool()> ready;             // the oldest started frame can finish now
  std::function<ProcessedFrame()> finish;  // finish the oldest: its frame and result
  // The runtime gives this function to the stage at Start(): call it whenever `ready` may have
  // turned true (from any thread; it takes the runtime's lock).
  std::function<void(std::function<void()>)> set_notify;
  size_t depth = 2;  // at most this many frames started at once (1: one at a time)
};

class Runtime {
 public:
  using ProcessFn = std::function<core::FrameResult(const core::Frame&)>;
  using SinkFn = std::function<void(const ProcessedFrame&)>;

  static std::unique_ptr<Runtime> Start(const RuntimeConfig& config,
                                        std::unique_ptr<io::VideoSource> source, ProcessFn process,
                                        std::vector<SinkFn> sinks);
  static std::unique_ptr<Runtime> Start(const RuntimeConfig& config,
                                        std::unique_ptr<io::VideoSource> source,
                                        StagedProcess staged, std::vector<SinkFn> sinks);
  ~Runtime();

  // Stops the source, lets the worker and publisher finish what they hold, joins. Idempotent.
  void Stop();
  // Blocks until the source has ended and everything was published, or Stop().
  void Wait();
  // Waits at most `seconds`; true when finished.
  bool WaitFor(double seconds);

  RuntimeStats Stats() const;
  // A frame was processed within the last `within_s` seconds (the systemd watchdog's test).
  bool Progressing(double within_s) const;
  const io::VideoSource& Source() const { return *source_; }

 private:
  Runtime() = default;
  static std::unique_ptr<Runtime> Start(const RuntimeConfig& config,
                                        std::unique_ptr<io::VideoSource> source, ProcessFn process,
                                        std::vector<SinkFn> sinks,
                                        std::optional<StagedProcess> staged);
  void CaptureLoop();
  void WorkerLoop();
  void StagedWorkerLoop();
  // Counts a processed frame and queues it for the publisher (lock held).
  void Done(ProcessedFrame p, std::unique_lock<std::mutex>* lock);
  void PublishLoop();

  RuntimeConfig config_;
  std::unique_ptr<io::VideoSource> source_;
  ProcessFn process_;
  std::optional<StagedProcess> staged_;
  std::vector<SinkFn> sinks_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<core::Frame> slot_;  // newest captured frame, not yet taken
  std::deque<ProcessedFrame> queue_;
  bool capture_done_ = false, worker_done_ = false, publish_done_ = false;
  std::atomic<bool> stop_{false};
  RuntimeStats stats_;
  std::deque<int64_t> in_times_us_, done_times_us_;  // steady stamps within the FPS window
  std::deque<double> latencies_ms_;

  std::thread capture_, worker_, publisher_;
};

}  // namespace p2cws::runner
