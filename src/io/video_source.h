// VideoSource — frames from a video file, a folder of images, a single image, a camera index
// or a network stream (rtsp://, http://).
//
// Inputs:  a URI (path, folder, "cam:0", rtsp://...).
// Outputs: core::Frame with a 0-based index and t_us from the source clock (file: index / fps;
//          live: steady clock since open).
// Errors:  Open() throws core::Error naming the URI when it cannot be opened or yields no
//          first frame. A frame that fails to decode mid-stream is counted in
//          Stats().decode_failures and skipped (up to `max_consecutive_failures`, after which the
//          source reports end of stream, or — for live sources — reconnects).
#pragma once

#include <memory>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "core/types.h"

namespace p2cws::io {

struct VideoSourceConfig {
  std::string uri;
  int max_consecutive_failures = 25;  // frames; a file with more than this is treated as ended
  int reconnect_attempts = 5;         // live sources only
  double reconnect_delay_s = 1.0;     // live sources only, seconds between attempts
  double fallback_fps = 25.0;         // used when the container reports no frame rate
};

struct VideoSourceStats {
  int64_t frames_read = 0;
  int64_t decode_failures = 0;  // frames that could not be decoded and were skipped
  int64_t reconnects = 0;
};

class VideoSource {
 public:
  static std::unique_ptr<VideoSource> Open(const VideoSourceConfig& config);

  // Next frame; false at the end of the stream.
  bool Read(core::Frame* frame);

  double Fps() const { return fps_; }
  int Width() const { return width_; }
  int Height() const { return height_; }
  // Total frames if known (files, image folders), else -1.
  int64_t FrameCount() const { return frame_count_; }
  bool IsLive() const { return live_; }
  const VideoSourceStats& Stats() const { return stats_; }
  const std::string& Uri() const { return config_.uri; }

 private:
  explicit VideoSource(VideoSourceConfig config) : config_(std::move(config)) {}
  bool OpenCapture();
  bool ReadImageFile(cv::Mat* image);

  VideoSourceConfig config_;
  cv::VideoCapture capture_;
  std::vector<std::string> image_files_;  // folder / single-image mode
  size_t next_image_ = 0;
  bool live_ = false;
  double fps_ = 0;
  int width_ = 0, height_ = 0;
  int64_t frame_count_ = -1;
  int64_t next_index_ = 0;
  int64_t open_steady_us_ = 0;
  cv::Mat pending_;  // first frame, read at Open() to validate the source
  VideoSourceStats stats_;
};

// True when `path` names an image file by extension (png, jpg, jpeg, bmp, tif, tiff, webp).
bool IsImagePath(const std::string& path);

}  // namespace p2cws::io
