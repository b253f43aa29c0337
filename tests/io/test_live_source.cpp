// Live sources against a real local RTSP server (tools/rtsp_test_server.py: GStreamer's RTSP
// server from Debian) killed and restarted, a frozen stream, looped / paced files and a
// corrupted file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "common/mqtt_test_util.h"  // FreeLoopbackPort, PortAccepts, WaitFor
#include "common/rtsp_test_util.h"
#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "io/video_source.h"

namespace p2cws::io {
namespace {

using p2cws::testing::HaveRtspServerDeps;
using p2cws::testing::RtspServer;
using p2cws::testing::WaitFor;

// Reads frames on a capture thread (as the runtime does) and records what it saw.
struct Reader {
  explicit Reader(VideoSource* s) : src(s) {
    thread = std::thread([this] {
      core::Frame f;
      while (src->Read(&f)) {
        std::lock_guard<std::mutex> lock(mu);
        arrivals.push_back(f.arrival_steady_us);
        indices.push_back(f.index);
      }
    });
  }
  ~Reader() { Stop(); }
  void Stop() {
    src->RequestStop();
    if (thread.joinable()) thread.join();
  }
  size_t Count() {
    std::lock_guard<std::mutex> lock(mu);
    return arrivals.size();
  }
  VideoSource* src;
  std::thread thread;
  std::mutex mu;
  std::vector<int64_t> arrivals, indices;
};

TEST(LiveSource, RtspServerKilledAndRestarted) {
  if (!HaveRtspServerDeps()) GTEST_SKIP() << "gir1.2-gst-rtsp-server-1.0 not installed";
  RtspServer server;
  ASSERT_TRUE(server.Start());
  VideoSourceConfig c;
  c.uri = server.Uri();
  c.reconnect_attempts = -1;  // forever
  c.reconnect_delay_s = 0.2;
  c.reconnect_max_delay_s = 0.8;
  c.open_timeout_s = 10;  // probing a fresh RTSP session takes ~2 s here
  c.read_timeout_s = 3;
  auto src = VideoSource::Open(c);
  ASSERT_TRUE(src->IsLive());
  EXPECT_EQ(src->Width(), 320);
  Reader reader(src.get());
  ASSERT_TRUE(WaitFor([&] { return reader.Count() >= 10; }, 10));
  EXPECT_EQ(src->State(), SourceState::kOk);

  server.Kill();
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitFor([&] { return src->State() == SourceState::kReconnecting; }, 5))
      << "state " << SourceStateName(src->State());
  const size_t before = reader.Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(src->State(), SourceState::kReconnecting);  // still degraded while down
  EXPECT_GE(src->Stats().reconnect_failures, 1);
  ASSERT_TRUE(server.Start());
  const auto restarted = std::chrono::steady_clock::now();
  // Bound: the backoff cap (0.8 s + 30 % jitter) plus an open and a first frame.
  ASSERT_TRUE(WaitFor([&] { return reader.Count() >= before + 10; }, 6))
      << "no frames within 6 s of the restart";
  EXPECT_EQ(src->State(), SourceState::kOk);
  const auto s = src->Stats();
  EXPECT_GE(s.reconnects, 1);
  reader.Stop();
  EXPECT_EQ(src->State(), SourceState::kEnded);
  // Arrival stamps are monotonic and indices contiguous across the outage.
  for (size_t i = 1; i < reader.arrivals.size(); ++i) {
    EXPECT_GE(reader.arrivals[i], reader.arrivals[i - 1]);
    EXPECT_EQ(reader.indices[i], reader.indices[i - 1] + 1);
  }
  (void)killed;
  (void)restarted;
}

TEST(LiveSource, FrozenStreamIsDetectedAndReopened) {
  if (!HaveRtspServerDeps()) GTEST_SKIP() << "gir1.2-gst-rtsp-server-1.0 not installed";
  RtspServer server({"--frozen"});
  ASSERT_TRUE(server.Start());
  VideoSourceConfig c;
  c.uri = server.Uri();
  c.reconnect_attempts = -1;
  c.reconnect_delay_s = 0.1;
  c.frozen_after_s = 1.0;
  c.frozen_reconnect_s = 2.0;
  auto src = VideoSource::Open(c);
  Reader reader(src.get());
  ASSERT_TRUE(WaitFor([&] { return src->State() == SourceState::kFrozen; }, 8));
  ASSERT_TRUE(WaitFor([&] { return src->Stats().reconnects >= 1; }, 8));
  reader.Stop();
  const auto s = src->Stats();
  EXPECT_GT(s.stale_frames, 5);  // 10 fps of identical frames were skipped, not delivered
  EXPECT_GE(s.frozen_events, 1);
  // Only fresh frames reach the caller: the first one, and no copy of it after the reopen.
  EXPECT_EQ(reader.Count(), 1u);
  EXPECT_NE(src->State(), SourceState::kOk);
}

TEST(FileSource, LoopedFileKeepsItsClockAndPacedFileRunsAtItsRate) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  VideoSourceConfig c;
  c.uri = core::DemoVideo();
  c.loop = true;
  auto src = VideoSource::Open(c);
  ASSERT_EQ(src->FrameCount(), 795);
  core::Frame f;
  for (int i = 0; i < 800; ++i) ASSERT_TRUE(src->Read(&f)) << i;
  EXPECT_EQ(f.index, 799);
  EXPECT_EQ(f.t_us, 79900000);  // 10 fps, continuing across the restart
  EXPECT_EQ(src->Stats().loops, 1);

  c.loop = false;
  c.realtime = true;
  src = VideoSource::Open(c);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(src->Read(&f));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 0.45);  // frame 5 is due 0.5 s after open
}

TEST(FileSource, DemoNamesTheBundledVideoAndSaysWhenItIsNotInstalled) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  VideoSourceConfig c;
  c.uri = "demo";
  auto src = VideoSource::Open(c);
  EXPECT_EQ(src->FrameCount(), 795);  // vtest.avi, 768x576
  EXPECT_EQ(src->Width(), 768);
  EXPECT_EQ(src->Height(), 576);
  setenv("P2CWS_DEMO_VIDEO", "/nonexistent/vtest.avi", 1);
  try {
    VideoSource::Open(c);
    ADD_FAILURE() << "a missing demo video opened";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/vtest.avi: not installed (apt-get install "
                                         "opencv-doc"),
              std::string::npos)
        << e.what();
  }
  unsetenv("P2CWS_DEMO_VIDEO");
}

TEST(FileSource, CorruptedFileSkipsAndCountsFramesAndCompletes) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  const std::string path = ::testing::TempDir() + "/vtest-corrupt.avi";
  {
    std::ifstream in(core::DemoVideo(), std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 1000000u);
    // Garbage over ~5 % of the file in the middle, and the last 20 % cut off.
    for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + bytes.size() / 20; ++i) {
      bytes[i] = static_cast<char>((i * 2654435761u) >> 13);
    }
    bytes.resize(bytes.size() * 8 / 10);
    std::ofstream(path, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  VideoSourceConfig c;
  c.uri = path;
  auto src = VideoSource::Open(c);
  core::Frame f;
  int64_t n = 0;
  while (src->Read(&f)) ++n;
  const auto s = src->Stats();
  EXPECT_EQ(s.frames_read, n);
  EXPECT_LT(n, 795);
  EXPECT_GT(n, 300);
  EXPECT_GT(s.decode_failures, 0);
  EXPECT_EQ(src->State(), SourceState::kEnded);
}

}  // namespace
}  // namespace p2cws::io
