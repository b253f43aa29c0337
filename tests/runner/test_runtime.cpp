// Runtime threading contract with a fake per-frame function on the real demo video: offline
// drops nothing and keeps order; live keeps only the newest frame and never falls behind;
// failures are counted, not fatal.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/paths.h"
#include "runner/runtime.h"

namespace p2cws::runner {
namespace {

std::unique_ptr<io::VideoSource> Demo(bool realtime, bool loop = false) {
  io::VideoSourceConfig c;
  c.uri = core::DemoVideo();
  c.realtime = realtime;
  c.loop = loop;
  return io::VideoSource::Open(c);
}

struct Recorder {
  std::mutex mu;
  std::vector<int64_t> indices;
  std::vector<int64_t> result_indices;
  void operator()(const ProcessedFrame& p) {
    std::lock_guard<std::mutex> lock(mu);
    indices.push_back(p.frame.index);
    result_indices.push_back(p.result.frame_index);
  }
};

core::FrameResult SlowProcess(const core::Frame& f, int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  core::FrameResult r;
  r.frame_index = f.index;
  r.t_us = f.t_us;
  return r;
}

TEST(Runtime, OfflineDropsNothingAndKeepsOrder) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  RuntimeConfig c;
  c.live = false;
  c.max_frames = 60;
  c.publish_queue = 2;  // small on purpose: back-pressure, not drops
  Recorder rec;
  auto rt = Runtime::Start(c, Demo(false), [](const core::Frame& f) { return SlowProcess(f, 2); },
                           {[&](const ProcessedFrame& p) {
                             std::this_thread::sleep_for(std::chrono::milliseconds(3));
                             rec(p);
                           }});
  rt->Wait();
  const auto s = rt->Stats();
  EXPECT_EQ(s.frames_in, 60);
  EXPECT_EQ(s.frames_processed, 60);
  EXPECT_EQ(s.dropped_capture, 0);
  EXPECT_EQ(s.dropped_publish, 0);
  EXPECT_FALSE(s.running);
  ASSERT_EQ(rec.indices.size(), 60u);
  for (int64_t i = 0; i < 60; ++i) {
    EXPECT_EQ(rec.indices[i], i);
    EXPECT_EQ(rec.result_indices[i], i);
  }
}

TEST(Runtime, LiveKeepsTheNewestFrameAndNeverFallsBehind) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  RuntimeConfig c;
  c.live = true;
  Recorder rec;
  // A 10 fps stand-in camera and a 250 ms pipeline: 2.5x too slow.
  auto rt =
      Runtime::Start(c, Demo(true, true), [](const core::Frame& f) { return SlowProcess(f, 250); },
                     {std::ref(rec)});
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  EXPECT_TRUE(rt->Progressing(1.0));
  rt->Stop();
  const auto s = rt->Stats();
  EXPECT_GE(s.frames_in, 20);
  EXPECT_GT(s.dropped_capture, 5);
  // Every captured frame was processed, dropped, or (at most one) still in the slot at Stop.
  EXPECT_LE(s.frames_processed + s.dropped_capture, s.frames_in);
  EXPECT_GE(s.frames_processed + s.dropped_capture + 1, s.frames_in);
  // Strictly increasing: the worker always took the newest frame, never an old one.
  for (size_t i = 1; i < rec.indices.size(); ++i) EXPECT_GT(rec.indices[i], rec.indices[i - 1]);
  // Not falling behind: latency stays at about one processing time plus a frame period (an
  // unbounded queue would reach seconds by now).
  EXPECT_LT(s.latency_max_ms, 1000);
  EXPECT_GE(s.latency_p50_ms, 250);
}

TEST(Runtime, FailuresAreCountedAndSkipped) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  RuntimeConfig c;
  c.live = false;
  c.max_frames = 10;
  Recorder rec;
  int sink_calls = 0;
  auto rt = Runtime::Start(c, Demo(false),
                           [](const core::Frame& f) {
                             if (f.index == 3) throw std::runtime_error("bad frame");
                             return SlowProcess(f, 0);
                           },
                           {[&](const ProcessedFrame& p) {
                              if (++sink_calls == 5) throw std::runtime_error("broker hiccup");
                            },
                            std::ref(rec)});
  rt->Wait();
  const auto s = rt->Stats();
  EXPECT_EQ(s.process_failures, 1);
  EXPECT_EQ(s.frames_processed, 9);
  EXPECT_EQ(s.sink_failures, 1);
  EXPECT_EQ(rec.indices.size(), 9u);  // the second sink still saw every processed frame
  EXPECT_FALSE(rt->Progressing(0.0));
}

// A two-part process for the staged worker: start() hands the frame to a "detection" thread
// that takes detect_ms, finish() takes finish_ms more on the worker. Records how many frames
// were already in the pipeline at each start().
class FakeTwoStage {
 public:
  FakeTwoStage(int detect_ms, int finish_ms, int64_t fail_finish_of = -1)
      : detect_ms_(detect_ms), finish_ms_(finish_ms), fail_finish_of_(fail_finish_of) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~FakeTwoStage() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  StagedProcess Stages() {
    StagedProcess sp;
    sp.start = [this](core::Frame f) {
      std::lock_guard<std::mutex> lock(mu_);
      max_pending_at_start = std::max(max_pending_at_start, entries_.size());
      auto e = std::make_shared<Entry>();
      e->frame = std::move(f);
      entries_.push_back(e);
      todo_.push_back(e);
      cv_.notify_all();
    };
    sp.pending = [this] {
      std::lock_guard<std::mutex> lock(mu_);
      return entries_.size();
    };
    sp.ready = [this] {
      std::lock_guard<std::mutex> lock(mu_);
      return !entries_.empty() && entries_.front()->detected;
    };
    sp.set_notify = [this](std::function<void()> n) {
      std::lock_guard<std::mutex> lock(mu_);
      notify_ = std::move(n);
    };
    sp.finish = [this] {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return entries_.front()->detected; });
      ProcessedFrame p;
      p.frame = std::move(entries_.front()->frame);
      entries_.pop_front();
      lock.unlock();
      if (p.frame.index == fail_finish_of_) throw std::runtime_error("bad frame");
      p.result = SlowProcess(p.frame, finish_ms_);
      return p;
    };
    return sp;
  }
  size_t max_pending_at_start = 0;

 private:
  void Loop() {
    std::unique_lock<std::mutex> lock(mu_);
    while (true) {
      cv_.wait(lock, [&] { return stop_ || !todo_.empty(); });
      if (stop_) return;
      auto e = todo_.front();
      todo_.pop_front();
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::milliseconds(detect_ms_));
      lock.lock();
      e->detected = true;
      cv_.notify_all();
      auto n = notify_;
      lock.unlock();
      if (n) n();
      lock.lock();
    }
  }
  int detect_ms_, finish_ms_;
  int64_t fail_finish_of_;
  std::mutex mu_;
  std::condition_variable cv_;
  struct Entry {
    core::Frame frame;
    bool detected = false;
  };
  std::deque<std::shared_ptr<Entry>> entries_;  // started, not finished
  std::deque<std::shared_ptr<Entry>> todo_;     // started, not yet detected
  std::function<void()> notify_;
  bool stop_ = false;
  std::thread thread_;
};

// Offline, staged: every frame, in order, and the next frame was started while the one before
// was still in the pipeline (the overlap the two parts exist for). A finish that throws is
// counted and the next frames go on.
TEST(Runtime, StagedOfflineOverlapsAndKeepsOrder) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  RuntimeConfig c;
  c.live = false;
  c.max_frames = 30;
  Recorder rec;
  auto fake = std::make_unique<FakeTwoStage>(40, 5, /*fail_finish_of=*/7);
  auto rt = Runtime::Start(c, Demo(false), fake->Stages(), {std::ref(rec)});
  rt->Wait();
  rt->Stop();
  const auto s = rt->Stats();
  EXPECT_EQ(s.frames_in, 30);
  EXPECT_EQ(s.frames_processed, 29);
  EXPECT_EQ(s.process_failures, 1);
  EXPECT_EQ(s.dropped_capture, 0);
  ASSERT_EQ(rec.indices.size(), 29u);
  for (size_t i = 0; i < rec.indices.size(); ++i)
    EXPECT_EQ(rec.indices[i], static_cast<int64_t>(i < 7 ? i : i + 1));
  EXPECT_EQ(fake->max_pending_at_start, 1u);  // never more than two in the pipeline
}

// Live with a camera slower than the pipeline (10 fps; 20 + 10 ms per frame): a detected frame
// is finished at once, not held until the next frame arrives (that would add up to 100 ms).
TEST(Runtime, StagedLiveFinishesWithoutWaitingForTheNextFrame) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  RuntimeConfig c;
  c.live = true;
  Recorder rec;
  auto fake = std::make_unique<FakeTwoStage>(20, 10);
  auto rt = Runtime::Start(c, Demo(true, true), fake->Stages(), {std::ref(rec)});
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  rt->Stop();
  const auto s = rt->Stats();
  EXPECT_GE(s.frames_processed, 15);
  // 30 ms of work per 100 ms frame: nothing should be dropped; one frame may be, when a loaded
  // test machine stalls the worker for a period (the property here is the latency).
  EXPECT_LE(s.dropped_capture, 1);
  EXPECT_GE(s.latency_p50_ms, 30);
  EXPECT_LT(s.latency_p50_ms, 80);  // 30 ms of work; waiting for the next frame would be >= 100
  for (size_t i = 1; i < rec.indices.size(); ++i) EXPECT_GT(rec.indices[i], rec.indices[i - 1]);
}

}  // namespace
}  // namespace p2cws::runner
