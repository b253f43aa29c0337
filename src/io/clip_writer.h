// ClipWriter — short annotated videos of chosen moments (the conflict clips of
// docs/ANALYTICS.md, "Clips and privacy"), made from an in-memory ring of the latest camera
// frames and encoded on a thread of its own.
//
//   publisher thread: Push(frame) ─▶ FrameRing (the last pre_s + ring_extra_s, bounded by frames
//                     and bytes) and every open clip ─▶ bounded queue ─▶ writer thread:
//                     BlurFaces, Annotator, the clip's pedestrian and vehicle highlighted,
//                     cv::VideoWriter into <dir>/<name>.part.mp4, renamed to <name> when complete.
//
// A clip: Start() at the moment of interest takes the ring's frames from `start_t_us - pre_s`
// on; each later Push() adds its frame; End(t) lets frames up to t + post_s in, and the first
// frame after that finishes the file. A clip is never longer than max_clip_s (then finished).
// Close() finishes the open clips with the frames there are.
//
// Queue:   at most queue_frames / queue_megabytes of frames wait (a frame shared by two clips is
//          counted twice). Full: with block_when_full (offline, `p2cws run`: nothing dropped,
//          the run waits like the annotated video's does) Push() waits; otherwise (live) the
//          clip that did not fit is dropped — its partial file deleted, counted, `gone` told —
//          and the caller never waits.
// Cap:     max_total_megabytes over the folder's complete clips (those there at construction
//          included, oldest by modification time first): the oldest are deleted, `gone` told.
// Errors:  the constructor throws core::Error naming the folder when it cannot be created. A
//          clip that cannot be opened or encoded is counted (failed), deleted, `gone` told.
// Threads: Push / Start / End / Close from one thread (the publisher); Stats() and Alive() from
//          any. `gone(name)` runs on the caller's thread (a drop, the cap at construction) or the
//          writer's (the cap, a failure).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/types.h"
#include "io/annotate.h"
#include "io/privacy.h"

namespace p2cws::io {

// One camera frame (its own pixels) and its results, shared by the ring and the clips using it.
struct ClipFrame {
  cv::Mat image;  // BGR
  core::FrameResult result;
  size_t Bytes() const;  // the pixels and an estimate of the result
};
using ClipFramePtr = std::shared_ptr<const ClipFrame>;

// The latest frames: at most max_frames and max_bytes (the oldest go first). One thread.
class FrameRing {
 public:
  FrameRing(size_t max_frames, size_t max_bytes);
  void Push(ClipFramePtr f);
  // The frames whose result.t_us >= t_us, oldest first.
  std::vector<ClipFramePtr> Since(int64_t t_us) const;
  size_t Frames() const { return frames_.size(); }
  size_t Bytes() const { return bytes_; }
  int64_t Evicted() const { return evicted_; }
  int64_t OldestTUs() const { return frames_.empty() ? 0 : frames_.front()->result.t_us; }

 private:
  size_t max_frames_, max_bytes_;
  std::deque<ClipFramePtr> frames_;
  size_t bytes_ = 0;
  int64_t evicted_ = 0;
};

struct ClipWriterConfig {
  std::string dir;    // the clips folder (created)
  double fps = 10;    // the source's; the clips play at it
  cv::Size size;      // frame size
  double pre_s = 5;   // before the start
  double post_s = 3;  // after the end
  double max_clip_s = 120;
  double ring_extra_s = 1;         // the ring holds pre_s + this
  double ring_megabytes = 512;     // and at most this (a shorter pre-roll beyond; counted)
  size_t queue_frames = 0;         // 0: twice the ring's frames
  double queue_megabytes = 0;      // 0: ring_megabytes
  bool block_when_full = false;    // see Queue above
  double max_total_megabytes = 0;  // 0: no cap
  // H.264 (libx264 through OpenCV's FFmpeg backend) in MP4: what browsers play. mp4v (MPEG-4
  // Part 2, annotated.mp4's) does not play in Chromium (docs/ANALYTICS.md, "Dashboard history").
  std::string fourcc = "avc1";
  PrivacyConfig privacy;
  // Ground metres -> image pixels (the site homography) to mark an OBU vehicle; may be empty.
  std::function<cv::Point2d(const cv::Point2d&)> ground_to_px;
};

// Which moment and whom to highlight.
struct ClipSpec {
  std::string name;            // file name inside dir, ending in .mp4
  int64_t start_t_us = 0;      // the moment (source clock); the clip starts pre_s before it
  int64_t pedestrian_id = -1;  // track id
  int64_t vehicle_id = -1;     // camera track id, or a GroundVehicle id (OBU)
  std::string caption;         // drawn under the status line
};

struct ClipWriterStats {
  int64_t started = 0, finished = 0;
  int64_t dropped_queue_full = 0, failed = 0, deleted_by_cap = 0;
  int64_t preroll_short = 0;  // the ring no longer held the whole pre-roll (its byte bound)
  int64_t frames_written = 0;
  double encode_s = 0;                     // writer thread time spent blurring, drawing, encoding
  int64_t bytes_written = 0;               // of the finished clips
  int64_t kept_clips = 0, kept_bytes = 0;  // in the folder, under the cap
  size_t ring_frames = 0, ring_bytes = 0, ring_max_frames = 0, ring_max_bytes = 0;
};

class ClipWriter {
 public:
  using Gone = std::function<void(const std::string& name)>;
  ClipWriter(ClipWriterConfig config, Annotator annotator, Gone gone = {});
  ~ClipWriter();
  ClipWriter(const ClipWriter&) = delete;
  ClipWriter& operator=(const ClipWriter&) = delete;

  // Every frame, in order. The frame is copied (`image` may be reused by the caller).
  void Push(const cv::Mat& image, const core::FrameResult& result);
  // A clip under `key` (once per key: false when it exists or existed). After the Push() of the
  // frame the moment belongs to.
  bool Start(uint64_t key, ClipSpec spec);
  void End(uint64_t key, int64_t end_t_us);
  // Started, and neither dropped nor failed so far.
  bool Alive(uint64_t key) const;
  // Finishes the open clips with the frames there are, waits for the writer. Idempotent.
  void Close();
  ClipWriterStats Stats() const;
  const ClipWriterConfig& Config() const { return config_; }

 private:
  struct Open {  // publisher side
    int64_t first_t_us = 0;
    int64_t end_t_us = -1;  // -1: not ended yet
  };
  enum class Kind { kFrame, kFinish, kAbort };
  struct Item {
    uint64_t key = 0;
    Kind kind = Kind::kFrame;
    ClipFramePtr frame;
    size_t bytes = 0;
  };
  struct Job {  // writer side
    ClipSpec spec;
    Annotator annotator;
    std::unique_ptr<cv::VideoWriter> writer;
    bool failed = false;
    int64_t frames = 0;
  };
  bool Enqueue(uint64_t key, Kind kind, ClipFramePtr frame);  // false: no room (drop mode)
  void Drop(uint64_t key);
  void Finish(uint64_t key);
  void Loop();
  void WriteFrame(uint64_t key, Job& job, const ClipFrame& f);
  void Complete(uint64_t key, Job& job);
  void Discard(uint64_t key, Job& job, bool failed);
  std::vector<std::string> ApplyCap();  // under mu_
  std::string PartPath(const std::string& name) const;

  ClipWriterConfig config_;
  Annotator annotator_;
  Gone gone_;
  FrameRing ring_;
  size_t queue_max_frames_, queue_max_bytes_;
  std::map<uint64_t, Open> open_;  // publisher thread
  std::set<uint64_t> used_keys_;   // publisher thread

  mutable std::mutex mu_;
  std::condition_variable changed_;
  std::deque<Item> queue_;
  size_t queued_bytes_ = 0;
  bool closing_ = false, closed_ = false;
  std::set<uint64_t> started_, dead_;                 // keys started; dropped or failed
  std::deque<std::pair<std::string, int64_t>> kept_;  // complete clips, oldest first
  int64_t kept_bytes_ = 0;
  ClipWriterStats stats_;
  std::map<uint64_t, Job> jobs_;  // writer thread (spec set by Start() under mu_)
  std::thread worker_;
};

}  // namespace p2cws::io
