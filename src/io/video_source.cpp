#include "io/video_source.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/error.h"

namespace p2cws::io {
namespace fs = std::filesystem;

namespace {
int64_t SteadyMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }
}  // namespace

bool IsImagePath(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}) {
    if (ext == e) return true;
  }
  return false;
}

std::unique_ptr<VideoSource> VideoSource::Open(const VideoSourceConfig& config) {
  if (config.uri.empty()) throw core::Error("video source: empty input URI");
  std::unique_ptr<VideoSource> src(new VideoSource(config));
  const std::string& uri = config.uri;
  src->live_ = StartsWith(uri, "cam:") || StartsWith(uri, "rtsp://") ||
               StartsWith(uri, "http://") || StartsWith(uri, "https://");
  if (!src->live_) {
    std::error_code ec;
    if (!fs::exists(uri, ec))
      throw core::Error("video source '" + uri + "': no such file or folder");
    if (fs::is_directory(uri, ec)) {
      for (const auto& e : fs::directory_iterator(uri)) {
        if (e.is_regular_file() && IsImagePath(e.path().string())) {
          src->image_files_.push_back(e.path().string());
        }
      }
      std::sort(src->image_files_.begin(), src->image_files_.end());
      if (src->image_files_.empty()) {
        throw core::Error("video source '" + uri + "': folder holds no image files");
      }
    } else if (IsImagePath(uri)) {
      src->image_files_.push_back(uri);
    }
  }
  if (!src->image_files_.empty()) {
    src->fps_ = config.fallback_fps;
    src->frame_count_ = static_cast<int64_t>(src->image_files_.size());
    // Validate with the first readable image.
    while (src->pending_.empty() && src->next_image_ < src->image_files_.size()) {
      src->ReadImageFile(&src->pending_);
    }
    if (src->pending_.empty()) {
      throw core::Error("video source '" + uri + "': none of the images could be decoded");
    }
  } else {
    if (!src->OpenCapture()) {
      throw core::Error("video source '" + uri +
                        "': cannot open (not a video OpenCV can decode, or stream unreachable)");
    }
    if (!src->capture_.read(src->pending_) || src->pending_.empty()) {
      throw core::Error("video source '" + uri + "': opened but no frame could be decoded");
    }
  }
  src->width_ = src->pending_.cols;
  src->height_ = src->pending_.rows;
  src->open_steady_us_ = SteadyMicros();
  return src;
}

bool VideoSource::OpenCapture() {
  const std::string& uri = config_.uri;
  if (StartsWith(uri, "cam:")) {
    int index = 0;
    try {
      index = std::stoi(uri.substr(4));
    } catch (const std::exception&) {
      throw core::Error("video source '" + uri + "': camera index after 'cam:' must be a number");
    }
    capture_.open(index);
  } else {
    capture_.open(uri, cv::CAP_ANY);
  }
  if (!capture_.isOpened()) return false;
  fps_ = capture_.get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0 && fps_ < 1000)) fps_ = config_.fallback_fps;
  const double n = capture_.get(cv::CAP_PROP_FRAME_COUNT);
  frame_count_ = (!live_ && n > 0) ? static_cast<int64_t>(n) : -1;
  return true;
}

bool VideoSource::ReadImageFile(cv::Mat* image) {
  const std::string& path = image_files_[next_image_++];
  *image = cv::imread(path, cv::IMREAD_COLOR);
  if (image->empty()) {
    ++stats_.decode_failures;
    spdlog::warn("video source: cannot decode image '{}', skipped", path);
    return false;
  }
  return true;
}

bool VideoSource::Read(core::Frame* frame) {
  cv::Mat image;
  if (!pending_.empty()) {
    image = pending_;
    pending_.release();
  } else if (!image_files_.empty()) {
    while (image.empty() && next_image_ < image_files_.size()) ReadImageFile(&image);
    if (image.empty()) return false;
  } else {
    int failures = 0;
    while (true) {
      if (capture_.read(image) && !image.empty()) break;
      // Files: a failed read is either the end or a corrupt frame; past the known frame
      // count it is the end, otherwise count and try the next one.
      if (!live_) {
        const double pos = capture_.get(cv::CAP_PROP_POS_FRAMES);
        if (frame_count_ < 0 || pos >= frame_count_ ||
            ++failures > config_.max_consecutive_failures) {
          return false;
        }
        ++stats_.decode_failures;
        continue;
      }
      ++stats_.decode_failures;
      if (++failures <= config_.max_consecutive_failures) continue;
      // Live: reconnect.
      bool ok = false;
      for (int a = 0; a < config_.reconnect_attempts && !ok; ++a) {
        spdlog::warn("video source '{}': stream lost, reconnecting ({}/{})", config_.uri, a + 1,
                     config_.reconnect_attempts);
        std::this_thread::sleep_for(std::chrono::duration<double>(config_.reconnect_delay_s));
        capture_.release();
        ok = OpenCapture();
        ++stats_.reconnects;
      }
      if (!ok) return false;
      failures = 0;
    }
  }
  frame->image_bgr = image;
  frame->index = next_index_++;
  frame->t_us = live_ ? SteadyMicros() - open_steady_us_
                      : static_cast<int64_t>(1e6 * static_cast<double>(frame->index) / fps_);
  ++stats_.frames_read;
  return true;
}

}  // namespace p2cws::io
