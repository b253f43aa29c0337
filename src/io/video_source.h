// VideoSource — frames from a video file, a folder of images, a single image, a camera index
// or a network stream (rtsp://, http://).
//
// Inputs:  a URI (path, folder, "cam:0", rtsp://...).
// Outputs: core::Frame with a 0-based index, t_us from the source clock (file: index / fps,
//          continuing across loops; live: steady clock since open) and arrival_steady_us, the
//          monotonic clock when Read() got it.
// Errors:  Open() throws core::Error naming the URI when it cannot be opened or yields no
//          first frame (with `wait_for_first_frame`, a live source instead retries forever).
//          A frame that fails to decode mid-stream is counted in Stats().decode_failures and
//          skipped (up to `max_consecutive_failures`, after which a file is treated as ended
//          and a live source reconnects).
// Live sources (docs/SERVICE.md): open / read timeouts (FFmpeg backend), reconnect with
// exponential backoff and jitter (forever when reconnect_attempts < 0), frozen-stream
// detection — consecutive bit-identical frames or a stream timestamp that stops advancing are
// "stale": skipped and counted, and after frozen_after_s without a fresh frame the state is
// kFrozen; after frozen_reconnect_s the stream is reopened. State() and Stats() may be read from
// any thread while another thread blocks in Read(); RequestStop() makes Read() return false.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "core/types.h"

namespace p2cws::io {

struct VideoSourceConfig {
  std::string uri;
  int max_consecutive_failures = 25;  // frames; a file with more than this is treated as ended
  int reconnect_attempts = 5;         // live sources only; < 0: forever (p2cws serve)
  double reconnect_delay_s = 1.0;     // live: first backoff delay, doubled per failed attempt
  double reconnect_max_delay_s = 30;  // live: backoff cap
  double reconnect_jitter = 0.3;      // live: +- this fraction of each delay, random
  double open_timeout_s = 10;         // live: connect + first packet (FFmpeg backend)
  double read_timeout_s = 5;          // live: no packet for this long = stream lost
  bool wait_for_first_frame = false;  // live: Open() retries (backoff) instead of throwing
  bool loop = false;                  // files / folders: start again at the end
  bool realtime = false;              // files / folders: deliver at the source's frame rate
  double frozen_after_s = 3.0;        // live: no fresh frame this long -> kFrozen
  double frozen_reconnect_s = 10.0;   // live: frozen this long -> reopen the stream
  double fallback_fps = 25.0;         // used when the container reports no frame rate
};

enum class SourceState : uint8_t {
  kOk = 0,        // frames are arriving
  kReconnecting,  // live: stream lost, retrying with backoff
  kFrozen,        // live: frames arrive but nothing changes (or timestamps stopped)
  kEnded,         // end of file / retries exhausted / stopped
};
const char* SourceStateName(SourceState s);

struct VideoSourceStats {
  int64_t frames_read = 0;
  int64_t decode_failures = 0;  // frames that could not be decoded and were skipped
  int64_t reconnects = 0;       // successful re-opens
  int64_t reconnect_failures = 0;
  int64_t stale_frames = 0;   // live: identical / non-advancing frames skipped
  int64_t frozen_events = 0;  // live: transitions into kFrozen
  int64_t loops = 0;          // files: restarts at the end (loop)
};

class VideoSource {
 public:
  static std::unique_ptr<VideoSource> Open(const VideoSourceConfig& config);

  // Next frame; false at the end of the stream (or after RequestStop()).
  bool Read(core::Frame* frame);
  // Thread-safe: makes a blocking Read() (reconnect backoff, realtime pacing) return false.
  void RequestStop();

  double Fps() const { return fps_; }
  int Width() const { return width_; }
  int Height() const { return height_; }
  // Total frames if known (files, image folders), else -1.
  int64_t FrameCount() const { return frame_count_; }
  bool IsLive() const { return live_; }
  SourceState State() const { return state_.load(); }
  VideoSourceStats Stats() const;  // a copy; thread-safe
  const std::string& Uri() const { return config_.uri; }

 private:
  explicit VideoSource(VideoSourceConfig config) : config_(std::move(config)) {}
  bool OpenCapture();
  bool ReadImageFile(cv::Mat* image);
  bool ReadCapture(cv::Mat* image);  // files and live, with reconnect; false at the end
  bool Reconnect();                  // live: backoff until open or out of attempts / stopped
  bool SleepUnlessStopped(double seconds);
  bool IsStale(const cv::Mat& image);  // live: identical to the last fresh frame / time stuck
  void SetState(SourceState s);
  template <class F>
  void Count(F f) {
    std::lock_guard<std::mutex> lock(stats_mu_);
    f(stats_);
  }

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
  mutable std::mutex stats_mu_;
  VideoSourceStats stats_;
  std::atomic<SourceState> state_{SourceState::kOk};
  std::atomic<bool> stop_{false};
  // Live: frozen detection.
  cv::Mat last_fresh_;
  double last_pos_ms_ = -1;
  bool pos_advances_ = false;
  int64_t last_fresh_steady_us_ = 0;
  int64_t reopen_steady_us_ = 0;
  // Files: pacing (realtime).
  int64_t pace_start_steady_us_ = 0;
  uint64_t rng_state_ = 0x9E3779B97F4A7C15ull;
};

// True when `path` names an image file by extension (png, jpg, jpeg, bmp, tif, tiff, webp).
bool IsImagePath(const std::string& path);

}  // namespace p2cws::io
