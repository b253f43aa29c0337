// The runner's clocks (docs/ARCHITECTURE.md, "Time and frames"): every frame keeps t_us on the
// source's clock and gets unix_us — offline the run's start plus t_us, live the wall clock at
// its arrival — and the result carries both; every sink sees every frame in order and is
// closed with the last frame's times. No models: the pipeline is off.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/system.h"
#include "runner/runner.h"

namespace p2cws::runner {
namespace {

// A folder of `n` small images (10 fps: the image-folder source's default rate is checked
// through t_us differences, not assumed).
std::string ImageFolder(const std::string& name, int n) {
  std::string dir = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (int i = 0; i < n; ++i) {
    cv::Mat m(48, 64, CV_8UC3, cv::Scalar(i * 10, 0, 0));
    char f[64];
    std::snprintf(f, sizeof f, "/%03d.png", i);
    cv::imwrite(dir + f, m);
  }
  return dir;
}

struct RecordingSink : Sink {
  std::mutex mu;
  std::vector<int64_t> index, t_us, unix_us, result_t_us, result_unix_us;
  RunInfo info;
  RunEnd end;
  bool closed = false;
  void Open(const RunInfo& i) override { info = i; }
  void Write(const ProcessedFrame& p) override {
    std::lock_guard<std::mutex> lock(mu);
    index.push_back(p.frame.index);
    t_us.push_back(p.frame.t_us);
    unix_us.push_back(p.frame.unix_us);
    result_t_us.push_back(p.result.t_us);
    result_unix_us.push_back(p.result.unix_us);
  }
  void Close(const RunEnd& e) override {
    end = e;
    closed = true;
  }
};

RunnerConfig Config(const std::string& uri, bool live) {
  RunnerConfig c;
  c.source.uri = uri;
  c.source.realtime = live;  // paced like a camera
  c.pipeline_enabled = false;
  c.runtime.live = live;
  c.offline_unix_start_us = 1'800'000'000'000'000;
  return c;
}

TEST(RunnerTime, OfflineUnixTimeIsTheStartPlusSourceTime) {
  const std::string dir = ImageFolder("runner-offline", 6);
  RecordingSink sink;
  auto r = Runner::Start(Config(dir, false), nullptr, {&sink});
  r->Finish();
  ASSERT_EQ(sink.index.size(), 6u);
  for (size_t i = 0; i < sink.index.size(); ++i) {
    EXPECT_EQ(sink.index[i], static_cast<int64_t>(i));
    EXPECT_EQ(sink.unix_us[i], 1'800'000'000'000'000 + sink.t_us[i]) << i;
    EXPECT_EQ(sink.result_t_us[i], sink.t_us[i]);
    EXPECT_EQ(sink.result_unix_us[i], sink.unix_us[i]);
  }
  EXPECT_GT(sink.t_us[1], sink.t_us[0]);  // source time advances by the frame period
  EXPECT_TRUE(sink.closed);
  EXPECT_EQ(sink.end.last_t_us, sink.t_us.back());
  EXPECT_EQ(sink.end.last_unix_us, sink.unix_us.back());
  EXPECT_FALSE(sink.end.live);
  EXPECT_EQ(sink.info.width_px, 64);
  EXPECT_EQ(r->Summary()["frames"], 6);
}

TEST(RunnerTime, LiveUnixTimeIsTheArrivalOnTheWallClock) {
  const std::string dir = ImageFolder("runner-live", 4);
  RecordingSink sink;
  const int64_t before_us = core::UnixMicros();
  auto r = Runner::Start(Config(dir, true), nullptr, {&sink});
  ASSERT_TRUE(r->WaitFor(20));
  r->Stop();
  const int64_t after_us = core::UnixMicros();
  ASSERT_GE(sink.index.size(), 1u);
  for (size_t i = 0; i < sink.index.size(); ++i) {
    // The wall clock of the arrival, not the start plus the file's time.
    EXPECT_GE(sink.unix_us[i], before_us - 1000) << i;
    EXPECT_LE(sink.unix_us[i], after_us) << i;
    EXPECT_LT(sink.t_us[i], 60'000'000) << "source time stays the source's: " << i;
    EXPECT_EQ(sink.result_unix_us[i], sink.unix_us[i]);
    if (i > 0) EXPECT_GE(sink.unix_us[i], sink.unix_us[i - 1]);  // monotonic
  }
  EXPECT_TRUE(sink.end.live);
}

// A frame of another size mid-stream (a camera that came back at another resolution, a folder
// with one odd image) is counted and skipped, never run through a site of the first size; the
// unit says why it is degraded while it lasts.
TEST(RunnerTime, FrameOfAnotherSizeIsCountedAndSkipped) {
  const std::string dir = ImageFolder("runner-size", 5);
  cv::imwrite(dir + "/002.png", cv::Mat(24, 32, CV_8UC3, cv::Scalar(1, 2, 3)));
  RecordingSink sink;
  auto r = Runner::Start(Config(dir, false), nullptr, {&sink});
  ASSERT_TRUE(r->WaitFor(20));
  const auto problems = r->Problems();
  r->Stop();
  EXPECT_EQ(sink.index, (std::vector<int64_t>{0, 1, 3, 4}));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("32x24"), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("64x48"), std::string::npos) << problems[0];
  EXPECT_EQ(r->Summary()["frames_wrong_size"], 1);
  EXPECT_EQ(r->Summary()["frames"], 4);
}

// Live with a camera that is not there: Start() returns at once, the runner says why it is not
// running, and Stop() ends it promptly — the service's control plane never waits for a camera.
TEST(RunnerTime, LiveCameraAbsentDoesNotBlock) {
  RunnerConfig c = Config("rtsp://127.0.0.1:9/absent", true);
  c.source.open_timeout_s = 1;
  c.source.reconnect_delay_s = 0.2;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Runner::Start(c, nullptr, {});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  EXPECT_FALSE(r->WaitFor(1.5));
  EXPECT_FALSE(r->Progressing(5));
  EXPECT_EQ(r->Stats().source_state, io::SourceState::kReconnecting);
  const auto problems = r->Problems();
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems[0].find("camera unavailable"), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("absent"), std::string::npos) << problems[0];
  r->CheckStart();  // nothing fatal: still connecting
  r->Stop();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_EQ(r->Summary()["frames"], 0);
  EXPECT_EQ(r->Summary()["input"], "rtsp://127.0.0.1:9/absent");
}

}  // namespace
}  // namespace p2cws::runner
