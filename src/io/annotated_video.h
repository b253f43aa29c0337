// AnnotatedVideoWriter — blurs the faces (io/privacy.h), draws each frame's results
// (io::Annotator) and encodes the annotated video on a thread of its own. Drawing and encoding cost
// about 8 ms a frame at 768x576 on the development machine (a fifth of `p2cws run`'s CPU per
// frame); on the caller's thread they would hold up the pipeline, beside it they fill the cores'
// idle moments (docs/PERFORMANCE.md).
//
// Order:  frames are drawn and written in Submit() order (the Annotator keeps per-track trails,
//         so it must see them in order); the output equals drawing and writing on the caller's
//         thread, frame for frame.
// Queue:  at most `max_queued` frames wait; Submit() blocks beyond that, so an offline run never
//         drops a frame and memory stays bounded when encoding is the slowest stage.
// Format: MP4 (mp4v) where the OpenCV build can, else MJPG AVI (Path() says which).
// Errors: the constructor throws core::Error naming the folder when no writer can be created.
//         A frame that fails to draw or encode is counted (Failures()), logged once, and the
//         next frames still go out. Close() (or the destructor) writes what is queued, then
//         stops the thread and closes the file; Submit() after Close() throws.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>

#include "core/types.h"
#include "io/annotate.h"
#include "io/privacy.h"

namespace p2cws::io {

class AnnotatedVideoWriter {
 public:
  AnnotatedVideoWriter(const std::string& dir, double fps, cv::Size size, Annotator annotator,
                       PrivacyConfig privacy, size_t max_queued = 4);
  ~AnnotatedVideoWriter();
  AnnotatedVideoWriter(const AnnotatedVideoWriter&) = delete;
  AnnotatedVideoWriter& operator=(const AnnotatedVideoWriter&) = delete;

  const std::string& Path() const { return path_; }
  // `image` is drawn on: pass a copy the caller no longer touches (cv::Mat shares pixels).
  void Submit(cv::Mat image, core::FrameResult result, std::string status);
  void Close();
  int64_t Written() const;   // frames encoded so far
  int64_t Failures() const;  // frames that failed to draw or encode

 private:
  struct Item {
    cv::Mat image;
    core::FrameResult result;
    std::string status;
  };
  void Loop();

  std::string path_;
  cv::VideoWriter writer_;
  Annotator annotator_;  // the worker's only
  const PrivacyConfig privacy_;
  const size_t max_queued_;
  mutable std::mutex mu_;
  std::condition_variable changed_;
  std::deque<Item> queue_;
  bool closing_ = false;
  int64_t written_ = 0, failures_ = 0;
  std::thread worker_;
};

}  // namespace p2cws::io
