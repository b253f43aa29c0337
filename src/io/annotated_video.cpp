#include "io/annotated_video.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>
#include <string>
#include <utility>

#include "core/error.h"

namespace p2cws::io {

AnnotatedVideoWriter::AnnotatedVideoWriter(const std::string& dir, double fps, cv::Size size,
                                           Annotator annotator, PrivacyConfig privacy,
                                           size_t max_queued)
    : annotator_(std::move(annotator)),
      privacy_(privacy),
      max_queued_(std::max<size_t>(max_queued, 1)) {
  path_ = dir + "/annotated.mp4";
  writer_.open(path_, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, size);
  if (!writer_.isOpened()) {
    path_ = dir + "/annotated.avi";
    writer_.open(path_, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size);
  }
  if (!writer_.isOpened()) {
    throw core::Error("annotated video: cannot create a video writer in '" + dir + "'");
  }
  worker_ = std::thread([this] { Loop(); });
}

AnnotatedVideoWriter::~AnnotatedVideoWriter() { Close(); }

void AnnotatedVideoWriter::Submit(cv::Mat image, core::FrameResult result, std::string status) {
  std::unique_lock<std::mutex> lock(mu_);
  changed_.wait(lock, [&] { return closing_ || queue_.size() < max_queued_; });
  if (closing_) throw core::Error("annotated video: Submit() after Close() (" + path_ + ")");
  queue_.push_back({std::move(image), std::move(result), std::move(status)});
  changed_.notify_all();
}

void AnnotatedVideoWriter::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closing_ = true;
    changed_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
  writer_.release();
}

int64_t AnnotatedVideoWriter::Written() const {
  std::lock_guard<std::mutex> lock(mu_);
  return written_;
}

int64_t AnnotatedVideoWriter::Failures() const {
  std::lock_guard<std::mutex> lock(mu_);
  return failures_;
}

void AnnotatedVideoWriter::Loop() {
  for (;;) {
    Item item;
    {
      std::unique_lock<std::mutex> lock(mu_);
      changed_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;  // closing, and everything queued is written
      item = std::move(queue_.front());
      queue_.pop_front();
      changed_.notify_all();  // a blocked Submit() may go on
    }
    std::string error;
    try {
      BlurFaces(item.image, item.result, privacy_);
      annotator_.Draw(item.result, item.status, &item.image);
      writer_.write(item.image);
    } catch (const std::exception& e) {
      error = e.what();
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (error.empty()) {
      ++written_;
    } else if (failures_++ == 0) {
      spdlog::warn("annotated video {}: frame {} not written: {}", path_, item.result.frame_index,
                   error);
    }
  }
}

}  // namespace p2cws::io
