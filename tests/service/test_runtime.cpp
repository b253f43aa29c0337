// Runtime threading contract with a fake per-frame function on the real demo video: offline
// drops nothing and keeps order; live keeps only the newest frame and never falls behind;
// failures are counted, not fatal.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/paths.h"
#include "service/runtime.h"

namespace p2cws::service {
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

}  // namespace
}  // namespace p2cws::service
