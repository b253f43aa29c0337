// AnnotatedVideoWriter: drawing and encoding on the writer's thread give the same video as on
// the caller's thread (frame for frame, after decoding), in order, with back-pressure; a frame
// that cannot be drawn is counted and the rest still go out.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/annotated_video.h"

namespace p2cws::io {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("p2cws_annotated_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

// Frame i: a gradient that moves with i, and one confirmed track walking right, so that the
// Annotator's trail (state kept between frames) differs when frames come out of order.
cv::Mat Image(int i) {
  cv::Mat m(120, 160, CV_8UC3);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      m.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>((x + 7 * i) % 256), static_cast<uchar>((y * 2) % 256),
                    static_cast<uchar>(i * 9));
  return m;
}

core::FrameResult Result(int i) {
  core::FrameResult r;
  r.frame_index = i;
  core::Track t;
  t.id = 3;
  t.state = core::TrackState::kConfirmed;
  t.box = {10.0f + 8.0f * static_cast<float>(i), 30.0f, 20.0f, 50.0f};
  t.score = 0.7f;
  r.tracks.push_back(t);
  return r;
}

std::vector<cv::Mat> Decode(const std::string& path) {
  cv::VideoCapture cap(path);
  std::vector<cv::Mat> frames;
  cv::Mat f;
  while (cap.read(f)) frames.push_back(f.clone());
  return frames;
}

constexpr int kFrames = 12;

TEST(AnnotatedVideoWriter, SameVideoAsDrawingOnTheCallersThreadInOrder) {
  const std::string async_dir = TempDir("async"), sync_dir = TempDir("sync");
  std::string path;
  {
    // A queue of three: Submit() outruns the writer, so frames wait together (and a writer
    // that took the newest first would reorder them) and Submit() blocks when the queue is full.
    AnnotatedVideoWriter w(async_dir, 10.0, {160, 120}, Annotator(), PrivacyConfig(),
                           /*max_queued=*/3);
    path = w.Path();
    for (int i = 0; i < kFrames; ++i) w.Submit(Image(i), Result(i), "frame " + std::to_string(i));
    w.Close();
    EXPECT_EQ(w.Written(), kFrames);
    EXPECT_EQ(w.Failures(), 0);
    EXPECT_THROW(w.Submit(Image(0), Result(0), ""), core::Error);
  }
  // The reference: the same face blur, Annotator and codec, on this thread.
  const bool mp4 = fs::path(path).extension() == ".mp4";
  const std::string ref_path = sync_dir + (mp4 ? "/annotated.mp4" : "/annotated.avi");
  {
    cv::VideoWriter ref(ref_path,
                        mp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                            : cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                        10.0, {160, 120});
    ASSERT_TRUE(ref.isOpened());
    Annotator a;
    for (int i = 0; i < kFrames; ++i) {
      cv::Mat img = Image(i);
      BlurFaces(img, Result(i), PrivacyConfig());
      a.Draw(Result(i), "frame " + std::to_string(i), &img);
      ref.write(img);
    }
  }
  const auto got = Decode(path), want = Decode(ref_path);
  ASSERT_EQ(got.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(want.size(), static_cast<size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_EQ(cv::norm(got[i], want[i], cv::NORM_INF), 0.0) << "frame " << i;
  }
  // And the frames are not all alike (a writer that repeated one frame would fail above, but
  // only if the frames differ).
  EXPECT_GT(cv::norm(want[0], want[kFrames - 1], cv::NORM_INF), 50.0);
}

TEST(AnnotatedVideoWriter, AFrameThatCannotBeDrawnIsCountedAndTheRestGoOut) {
  // A float image: the encoder refuses it (OpenCV asserts 8-bit depth), the writer counts it.
  const std::string dir = TempDir("bad");
  AnnotatedVideoWriter w(dir, 10.0, {160, 120}, Annotator(), PrivacyConfig());
  w.Submit(Image(0), Result(0), "ok");
  w.Submit(cv::Mat(120, 160, CV_32FC2), Result(1), "not a BGR image");  // not 8-bit: refused
  w.Submit(Image(2), Result(2), "ok");
  const std::string path = w.Path();
  w.Close();
  EXPECT_EQ(w.Failures(), 1);
  EXPECT_EQ(w.Written(), 2);
  EXPECT_EQ(Decode(path).size(), 2u);
}

TEST(AnnotatedVideoWriter, NoWriterInAMissingFolderNamesIt) {
  try {
    AnnotatedVideoWriter w("/nonexistent/p2cws/out", 10.0, {160, 120}, Annotator(),
                           PrivacyConfig());
    FAIL() << "expected core::Error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/p2cws/out"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace p2cws::io
