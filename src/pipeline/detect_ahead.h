// DetectAhead — a Pipeline on two threads (docs/PERFORMANCE.md, "Two cores").
//
//   caller:  Push(f0) Push(f1) Next()->f0 Push(f2) Next()->f1 ...       (track, pose, scene, ...)
//   helper:  detect f0 | detect f1, then pose crops of f0 | detect f2, then pose crops of f1 ...
//
// Detection is the one stage that needs nothing of the frames before it, so the helper thread
// runs it for the next frame while the caller finishes this one (Pipeline::Finish); when the
// detection is done, the helper takes pose crops of the frame being finished from the same work
// list (Pipeline::HelpPose), so the two cores share the per-frame work whatever the mix of
// detection and pose time. One inference thread per model on each: two threads inside one
// XNNPACK model were measured several times slower than one on a loaded 2-core machine.
//
// Contract
//   Results: Next() returns exactly what Pipeline::Process() would have returned for the same
//            frames in the same order (tests/pipeline/test_detect_ahead.cpp compares them).
//   Latency: a frame's result is ready one Next() later than with Process() — at the same
//            per-frame compute, the detector works on frame n+1 meanwhile: throughput rises,
//            frame-to-decision time does not fall.
//   Threads: Push/Next/Pending from one thread (the caller's); the pipeline must not be used
//            by anyone else while a DetectAhead holds it. The helper thread is joined by the
//            destructor, also with frames still queued.
//
// Example
//   DetectAhead ahead(pipeline.get());
//   while (source->Read(&frame)) {
//     ahead.Push(std::move(frame));
//     if (ahead.Pending() > 1) Use(ahead.Next());  // keep one frame in detection
//   }
//   while (ahead.Pending() > 0) Use(ahead.Next());
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "core/types.h"
#include "pipeline/pipeline.h"

namespace p2cws::pipeline {

class DetectAhead {
 public:
  struct Result {
    core::Frame frame;
    core::FrameResult result;
    int64_t pushed_steady_us = 0;  // when Push() received the frame
  };

  // `pipeline` must outlive this object. `pose_helper`: the helper thread also runs pose crops
  // (a second pose estimator is loaded).
  explicit DetectAhead(Pipeline* pipeline, bool pose_helper = true);
  ~DetectAhead();
  DetectAhead(const DetectAhead&) = delete;
  DetectAhead& operator=(const DetectAhead&) = delete;

  // Queues the frame; its detection starts on the helper thread as soon as the ones before it
  // are done.
  void Push(core::Frame frame);
  // Frames pushed and not yet returned by Next().
  size_t Pending() const;
  // The oldest pending frame's detection is done: Next() will not wait for it.
  bool FrontReady() const;
  // Called on the helper thread after each detection (without this object's lock held): for a
  // caller that waits for new frames and for FrontReady() at once (service/runtime.h).
  void SetOnDetected(std::function<void()> f);
  // Finishes the oldest pending frame on the calling thread (waits for its detection first).
  // `before`, if set, is called with that frame just before: for inputs that must be fed in the
  // frame's time (a replay of vehicle reports). Precondition: Pending() > 0.
  Result Next(const std::function<void(const core::Frame&)>& before = {});

 private:
  struct Entry {
    core::Frame frame;
    int64_t sequence = -1;  // among the non-empty frames; -1: empty image
    int64_t pushed_steady_us = 0;
    bool detected = false;
    Pipeline::DetectOutcome outcome;
  };
  void HelperLoop();

  Pipeline* pipeline_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Entry>> pending_;    // pushed, not yet returned
  std::deque<std::shared_ptr<Entry>> to_detect_;  // pushed, detection not yet started
  int64_t next_sequence_ = 0;
  bool stop_ = false;
  std::function<void()> on_detected_;
  std::thread helper_;
};

}  // namespace p2cws::pipeline
