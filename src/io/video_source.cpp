#include "io/video_source.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/error.h"
#include "core/paths.h"
#include "core/system.h"

namespace p2cws::io {
namespace fs = std::filesystem;

namespace {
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

std::unique_ptr<VideoSource> VideoSource::Open(const VideoSourceConfig& requested) {
  if (requested.uri.empty()) throw core::Error("video source: empty input URI");
  VideoSourceConfig config = requested;
  // "demo": the bundled demo video (Debian opencv-doc's vtest.avi, P2CWS_DEMO_VIDEO).
  if (config.uri == "demo") {
    config.uri = core::DemoVideo();
    if (!core::FileExists(config.uri))
      throw core::Error("video source 'demo' is " + config.uri +
                        ": not installed (apt-get install opencv-doc, or set P2CWS_DEMO_VIDEO)");
  }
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
    // A live stream may need a few packets before the first complete frame.
    auto first_frame = [&] {
      const int tries = src->live_ ? std::max(1, config.max_consecutive_failures) : 1;
      for (int i = 0; i < tries; ++i) {
        if (src->capture_.read(src->pending_) && !src->pending_.empty()) return true;
      }
      return false;
    };
    bool ok = src->OpenCapture() && first_frame();
    if (!ok && src->live_ && config.wait_for_first_frame) {
      spdlog::warn("video source '{}': not reachable yet, retrying with backoff", uri);
      while (!ok && src->Reconnect()) ok = first_frame();
    }
    if (!ok && !src->capture_.isOpened()) {
      throw core::Error("video source '" + uri +
                        "': cannot open (not a video OpenCV can decode, or stream unreachable)");
    }
    if (!ok) throw core::Error("video source '" + uri + "': opened but no frame could be decoded");
  }
  src->width_ = src->pending_.cols;
  src->height_ = src->pending_.rows;
  src->open_steady_us_ = core::SteadyMicros();
  src->last_fresh_steady_us_ = src->reopen_steady_us_ = src->open_steady_us_;
  if (src->live_) src->IsStale(src->pending_);  // the first frame is the reference
  src->pace_start_steady_us_ = src->open_steady_us_;
  src->state_ = SourceState::kOk;
  return src;
}

const char* SourceStateName(SourceState s) {
  switch (s) {
    case SourceState::kOk:
      return "ok";
    case SourceState::kReconnecting:
      return "reconnecting";
    case SourceState::kFrozen:
      return "frozen";
    case SourceState::kEnded:
      return "ended";
  }
  return "ended";
}

VideoSourceStats VideoSource::Stats() const {
  std::lock_guard<std::mutex> lock(stats_mu_);
  return stats_;
}

void VideoSource::RequestStop() { stop_ = true; }

void VideoSource::SetState(SourceState s) {
  const SourceState old = state_.exchange(s);
  if (old == s) return;
  if (s == SourceState::kFrozen) Count([](VideoSourceStats& st) { ++st.frozen_events; });
  if (s == SourceState::kOk && (old == SourceState::kReconnecting || old == SourceState::kFrozen)) {
    spdlog::info("video source '{}': frames again (was {})", config_.uri, SourceStateName(old));
  } else if (s == SourceState::kFrozen) {
    spdlog::warn("video source '{}': frozen (no new frame content for {:.1f} s)", config_.uri,
                 config_.frozen_after_s);
  }
}

bool VideoSource::SleepUnlessStopped(double seconds) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(seconds));
  while (!stop_) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= end) return true;
    std::this_thread::sleep_for(
        std::min<std::chrono::steady_clock::duration>(end - now, std::chrono::milliseconds(50)));
  }
  return false;
}

bool VideoSource::Reconnect() {
  SetState(SourceState::kReconnecting);
  double delay = config_.reconnect_delay_s;
  for (int a = 0; config_.reconnect_attempts < 0 || a < config_.reconnect_attempts; ++a) {
    // Exponential backoff with jitter, so that many units behind one NVR do not retry in step.
    rng_state_ = rng_state_ * 6364136223846793005ull + 1442695040888963407ull;
    const double u = static_cast<double>(rng_state_ >> 11) / static_cast<double>(1ull << 53);
    const double wait = delay * (1 + config_.reconnect_jitter * (2 * u - 1));
    if (a < 3 || a % 20 == 0) {
      spdlog::warn("video source '{}': stream lost, reconnect attempt {} in {:.2f} s", config_.uri,
                   a + 1, wait);
    }
    if (!SleepUnlessStopped(wait)) return false;
    capture_.release();
    if (OpenCapture()) {
      Count([](VideoSourceStats& st) { ++st.reconnects; });
      // The new session's clock starts again; the last fresh image stays the reference, so a
      // camera that comes back still frozen is still frozen.
      last_pos_ms_ = -1;
      pos_advances_ = false;
      reopen_steady_us_ = core::SteadyMicros();
      return true;
    }
    Count([](VideoSourceStats& st) { ++st.reconnect_failures; });
    delay = std::min(config_.reconnect_max_delay_s, 2 * delay);
  }
  return false;
}

bool VideoSource::IsStale(const cv::Mat& image) {
  // A stream timestamp that stopped advancing (only trusted once it has advanced).
  const double pos_ms = capture_.get(cv::CAP_PROP_POS_MSEC);
  bool stale = false;
  if (pos_ms > 0 && last_pos_ms_ >= 0) {
    if (pos_ms > last_pos_ms_)
      pos_advances_ = true;
    else if (pos_advances_)
      stale = true;
  }
  // Bit-identical to the last fresh frame: a real sensor always has some noise.
  if (!stale && !last_fresh_.empty() && last_fresh_.size == image.size &&
      last_fresh_.type() == image.type()) {
    stale = cv::norm(last_fresh_, image, cv::NORM_INF) == 0;
  }
  if (!stale) {
    last_pos_ms_ = pos_ms;
    last_fresh_ = image;
  }
  return stale;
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
  } else if (live_) {
    // FFmpeg's open / read timeouts: a dead camera must not block a read forever.
    capture_.open(
        uri, cv::CAP_FFMPEG,
        {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, static_cast<int>(config_.open_timeout_s * 1000),
         cv::CAP_PROP_READ_TIMEOUT_MSEC, static_cast<int>(config_.read_timeout_s * 1000)});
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
    Count([](VideoSourceStats& st) { ++st.decode_failures; });
    spdlog::warn("video source: cannot decode image '{}', skipped", path);
    return false;
  }
  return true;
}

bool VideoSource::ReadCapture(cv::Mat* image) {
  int failures = 0;
  while (!stop_) {
    if (capture_.read(*image) && !image->empty()) {
      if (!live_) return true;
      const int64_t now = core::SteadyMicros();
      if (!IsStale(*image)) {
        last_fresh_steady_us_ = now;
        SetState(SourceState::kOk);
        return true;
      }
      Count([](VideoSourceStats& st) { ++st.stale_frames; });
      const double frozen_s = static_cast<double>(now - last_fresh_steady_us_) / 1e6;
      if (frozen_s > config_.frozen_after_s) SetState(SourceState::kFrozen);
      const double since_open_s =
          static_cast<double>(now - std::max(last_fresh_steady_us_, reopen_steady_us_)) / 1e6;
      if (since_open_s > config_.frozen_reconnect_s && !Reconnect()) break;
      continue;
    }
    // Files: a failed read is either the end or a corrupt frame; past the known frame count it
    // is the end, otherwise count and try the next one.
    if (!live_) {
      const double pos = capture_.get(cv::CAP_PROP_POS_FRAMES);
      if (frame_count_ < 0 || pos >= frame_count_ ||
          ++failures > config_.max_consecutive_failures) {
        return false;
      }
      Count([](VideoSourceStats& st) { ++st.decode_failures; });
      continue;
    }
    // Live: a stream that fails reads for read_timeout_s (or failed many in a row) is lost.
    Count([](VideoSourceStats& st) { ++st.decode_failures; });
    const double since_fresh_s =
        static_cast<double>(core::SteadyMicros() -
                            std::max(last_fresh_steady_us_, reopen_steady_us_)) /
        1e6;
    if (++failures <= config_.max_consecutive_failures && capture_.isOpened() &&
        since_fresh_s < config_.read_timeout_s) {
      continue;
    }
    if (!Reconnect()) break;
    failures = 0;
  }
  return false;
}

bool VideoSource::Read(core::Frame* frame) {
  if (stop_) {
    SetState(SourceState::kEnded);
    return false;
  }
  cv::Mat image;
  if (!pending_.empty()) {
    image = pending_;
    pending_.release();
  } else if (!image_files_.empty()) {
    while (image.empty() && next_image_ < image_files_.size()) ReadImageFile(&image);
    if (image.empty() && config_.loop && stats_.frames_read > 0) {
      next_image_ = 0;
      Count([](VideoSourceStats& st) { ++st.loops; });
      while (image.empty() && next_image_ < image_files_.size()) ReadImageFile(&image);
    }
  } else {
    bool ok = ReadCapture(&image);
    if (!ok && !live_ && config_.loop && !stop_ && stats_.frames_read > 0) {
      // Start the file again; reopening is more robust than seeking for every container.
      capture_.release();
      Count([](VideoSourceStats& st) { ++st.loops; });
      ok = OpenCapture() && ReadCapture(&image);
    }
    if (!ok) image.release();
  }
  if (image.empty()) {
    SetState(SourceState::kEnded);
    return false;
  }
  frame->image_bgr = image;
  frame->index = next_index_++;
  // Live: the steady clock since open. Files: index / fps; a looped file's index (and so its
  // clock) runs on across restarts.
  frame->t_us = live_ ? core::SteadyMicros() - open_steady_us_
                      : static_cast<int64_t>(1e6 * static_cast<double>(frame->index) / fps_);
  if (config_.realtime && !live_) {
    // A stand-in camera: deliver frame i at open + t_i.
    const int64_t due = pace_start_steady_us_ + frame->t_us;
    const int64_t wait = due - core::SteadyMicros();
    if (wait > 0 && !SleepUnlessStopped(static_cast<double>(wait) / 1e6)) {
      SetState(SourceState::kEnded);
      return false;
    }
  }
  frame->arrival_steady_us = core::SteadyMicros();
  Count([](VideoSourceStats& st) { ++st.frames_read; });
  return true;
}

}  // namespace p2cws::io
