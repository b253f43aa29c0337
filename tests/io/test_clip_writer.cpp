// ClipWriter (io/clip_writer.h): the ring's bounds; a clip's frames against the hand-computed
// window (5 s before the moment to 3 s after the end, read back with cv::VideoCapture); a writer
// that falls behind drops the clip and counts it without making the caller wait (and, told to
// block, drops nothing); the size cap deletes the oldest clips, those found at start included.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

#include "io/clip_writer.h"

namespace p2cws::io {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("p2cws_clips_" + name);
  fs::remove_all(d);
  return d.string();
}

constexpr double kFps = 10;
const cv::Size kSize(160, 120);

// Frame i at i / 10 s; its index in binary along the bottom (8 blocks of 20 x 16 px, black or
// white), read back from the decoded clip (the annotation draws at the top).
cv::Mat Image(int i) {
  cv::Mat m(kSize, CV_8UC3, cv::Scalar::all(128));
  for (int bit = 0; bit < 8; ++bit)
    m(cv::Rect(20 * bit, 100, 20, 16)).setTo(cv::Scalar::all((i >> bit) & 1 ? 255 : 0));
  return m;
}
core::FrameResult Result(int i) {
  core::FrameResult r;
  r.frame_index = i;
  r.t_us = static_cast<int64_t>(i) * 100000;
  return r;
}

struct Decoded {
  int frames = 0;
  double fps = 0;
  std::vector<int> index;  // per frame, the index Image() wrote
};
Decoded Decode(const std::string& path) {
  Decoded d;
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) return d;
  d.fps = cap.get(cv::CAP_PROP_FPS);
  cv::Mat f;
  while (cap.read(f)) {
    ++d.frames;
    int index = 0;
    for (int bit = 0; bit < 8; ++bit)
      if (cv::mean(f(cv::Rect(20 * bit + 4, 104, 12, 8)))[0] > 128) index |= 1 << bit;
    d.index.push_back(index);
  }
  return d;
}

ClipWriterConfig Config(const std::string& dir) {
  ClipWriterConfig c;
  c.dir = dir;
  c.fps = kFps;
  c.size = kSize;
  return c;
}

ClipSpec Spec(const std::string& name, double start_s) {
  ClipSpec s;
  s.name = name;
  s.start_t_us = static_cast<int64_t>(start_s * 1e6);
  return s;
}

TEST(ClipRing, KeepsTheLatestFramesWithinBothBounds) {
  auto frame = [](int i, cv::Size size) {
    auto f = std::make_shared<ClipFrame>();
    f->image = cv::Mat(size, CV_8UC3, cv::Scalar::all(0));
    f->result = Result(i);
    return ClipFramePtr(f);
  };
  FrameRing by_frames(61, 1u << 30);  // 6 s at 10 fps, and the one at the edge
  for (int i = 0; i < 100; ++i) by_frames.Push(frame(i, kSize));
  EXPECT_EQ(by_frames.Frames(), 61u);
  EXPECT_EQ(by_frames.Evicted(), 39);
  EXPECT_EQ(by_frames.OldestTUs(), 3900000);
  EXPECT_EQ(by_frames.Since(9000000).size(), 10u);  // t = 9.0 .. 9.9 s

  const size_t one = frame(0, {100, 100})->Bytes();  // 30000 pixel bytes and the result
  FrameRing by_bytes(1000, 10 * one + one / 2);
  for (int i = 0; i < 50; ++i) by_bytes.Push(frame(i, {100, 100}));
  EXPECT_EQ(by_bytes.Frames(), 10u);
  EXPECT_LE(by_bytes.Bytes(), 10 * one + one / 2);
  EXPECT_EQ(by_bytes.OldestTUs(), 4000000);
}

// A conflict that warns at t = 6 s and ends at t = 9 s, at 10 fps: the clip runs from 6 - 5 =
// 1 s to 9 + 3 = 12 s, both included: 111 frames, 11.1 s.
TEST(ClipWriter, ClipIsFiveSecondsBeforeTheWarningToThreeAfterTheEnd) {
  const std::string dir = TempDir("window");
  ClipWriterStats stats;
  {
    ClipWriter w(Config(dir), Annotator());
    for (int i = 0; i <= 150; ++i) {
      w.Push(Image(i), Result(i));
      if (i == 60) {
        EXPECT_TRUE(w.Start(7, Spec("7.mp4", 6.0)));
        EXPECT_FALSE(w.Start(7, Spec("7.mp4", 6.0)));  // once per key
      }
      if (i == 90) w.End(7, 9000000);
      if (i == 100) {
        EXPECT_TRUE(w.Alive(7));
      }
    }
    w.Close();
    stats = w.Stats();
  }
  EXPECT_EQ(stats.started, 1);
  EXPECT_EQ(stats.finished, 1);
  EXPECT_EQ(stats.frames_written, 111);
  EXPECT_EQ(stats.dropped_queue_full, 0);
  EXPECT_EQ(stats.preroll_short, 0);
  EXPECT_FALSE(fs::exists(dir + "/7.part.mp4"));
  const Decoded d = Decode(dir + "/7.mp4");
  ASSERT_EQ(d.frames, 111);
  EXPECT_NEAR(d.fps, kFps, 1e-6);
  EXPECT_NEAR(d.frames / d.fps, 11.1, 1e-6);
  for (int k = 0; k < d.frames; ++k) EXPECT_EQ(d.index[k], 10 + k);  // frames 10 (1 s) .. 120
  EXPECT_EQ(stats.bytes_written, static_cast<int64_t>(fs::file_size(dir + "/7.mp4")));
}

// Close() before the end: the clip is finished with the frames there are (t = 1 .. 7.9 s).
TEST(ClipWriter, ClipStillOpenAtCloseIsFinishedWithTheFramesThereAre) {
  const std::string dir = TempDir("close");
  {
    ClipWriter w(Config(dir), Annotator());
    for (int i = 0; i < 80; ++i) {
      w.Push(Image(i), Result(i));
      if (i == 60) w.Start(1, Spec("1.mp4", 6.0));
    }
  }  // the destructor closes
  EXPECT_EQ(Decode(dir + "/1.mp4").frames, 70);
}

TEST(ClipWriter, FallingBehindDropsTheClipCountsItAndNeverWaits) {
  const std::string dir = TempDir("drop");
  std::vector<std::string> gone;
  ClipWriterConfig c = Config(dir);
  c.queue_frames = 20;  // the 51 frames of pre-roll do not fit
  ClipWriter w(c, Annotator(), [&](const std::string& n) { gone.push_back(n); });
  for (int i = 0; i <= 60; ++i) w.Push(Image(i), Result(i));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(w.Start(3, Spec("3.mp4", 6.0)));
  for (int i = 61; i <= 100; ++i) w.Push(Image(i), Result(i));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  w.Close();
  EXPECT_FALSE(w.Alive(3));
  EXPECT_EQ(w.Stats().dropped_queue_full, 1);
  EXPECT_EQ(w.Stats().finished, 0);
  EXPECT_EQ(gone, std::vector<std::string>{"3.mp4"});
  EXPECT_FALSE(fs::exists(dir + "/3.mp4"));
  EXPECT_FALSE(fs::exists(dir + "/3.part.mp4"));
  EXPECT_LT(s, 1.0) << "the caller waited for the writer";

  // The same queue told to block: the caller waits, nothing is dropped.
  const std::string dir2 = TempDir("block");
  c.dir = dir2;
  c.block_when_full = true;
  ClipWriter b(c, Annotator());
  for (int i = 0; i <= 150; ++i) {
    b.Push(Image(i), Result(i));
    if (i == 60) b.Start(3, Spec("3.mp4", 6.0));
    if (i == 90) b.End(3, 9000000);
  }
  b.Close();
  EXPECT_EQ(b.Stats().dropped_queue_full, 0);
  EXPECT_EQ(Decode(dir2 + "/3.mp4").frames, 111);
}

// Three clips, then a writer whose cap holds the newest two: the oldest goes at start; a fourth
// clip pushes out the next oldest. A half-written file of a kill is removed.
TEST(ClipWriter, SizeCapDeletesTheOldestClipsFirst) {
  const std::string dir = TempDir("cap");
  int next = 0;  // frames go on in time from writer to writer
  auto one_clip = [&next](ClipWriter& w, uint64_t key, const std::string& name) {
    const int first = next;
    for (int i = first; i < first + 30; ++i, ++next) {
      w.Push(Image(i), Result(i));
      if (i == first + 5) w.Start(key, Spec(name, (first + 5) / kFps));
      if (i == first + 10) w.End(key, Result(i).t_us);
    }
  };
  // 0.3 s each side: every clip 12 frames (first + 2 .. first + 13), none reaching the previous.
  ClipWriterConfig c = Config(dir);
  c.pre_s = c.post_s = 0.3;
  {
    ClipWriter w(c, Annotator());
    for (int k = 1; k <= 3; ++k) {
      one_clip(w, k, "c" + std::to_string(k) + ".mp4");
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // distinct times
    }
  }
  std::ofstream(dir + "/c9.part.mp4") << "half";
  const double mib = 1024.0 * 1024.0;
  const auto size = [&](int k) { return fs::file_size(dir + "/c" + std::to_string(k) + ".mp4"); };
  ASSERT_TRUE(fs::exists(dir + "/c1.mp4") && fs::exists(dir + "/c2.mp4") &&
              fs::exists(dir + "/c3.mp4"));
  c.max_total_megabytes = (static_cast<double>(size(2) + size(3)) + size(3) / 2.0) / mib;
  std::vector<std::string> gone;
  ClipWriter w(c, Annotator(), [&](const std::string& n) { gone.push_back(n); });
  EXPECT_EQ(gone, std::vector<std::string>{"c1.mp4"});
  EXPECT_FALSE(fs::exists(dir + "/c1.mp4"));
  EXPECT_FALSE(fs::exists(dir + "/c9.part.mp4"));
  EXPECT_EQ(w.Stats().kept_clips, 2);
  one_clip(w, 4, "c4.mp4");
  w.Close();
  EXPECT_EQ(gone, (std::vector<std::string>{"c1.mp4", "c2.mp4"}));
  EXPECT_TRUE(fs::exists(dir + "/c3.mp4"));
  EXPECT_TRUE(fs::exists(dir + "/c4.mp4"));
  EXPECT_EQ(w.Stats().deleted_by_cap, 2);
  EXPECT_LE(w.Stats().kept_bytes, static_cast<int64_t>(c.max_total_megabytes * mib));
}

}  // namespace
}  // namespace p2cws::io
