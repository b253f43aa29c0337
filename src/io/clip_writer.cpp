#include "io/clip_writer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"

namespace p2cws::io {
namespace fs = std::filesystem;

namespace {

constexpr double kMiB = 1024.0 * 1024.0;
constexpr const char* kPartSuffix = ".part.mp4";
const cv::Scalar kHighlight(255, 0, 255);  // BGR magenta: no class or level uses it

bool EndsWith(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

int64_t Us(double s) { return static_cast<int64_t>(std::llround(s * 1e6)); }

void Mark(cv::Mat* img, const cv::Rect& r, const std::string& label) {
  cv::rectangle(*img, r, {255, 255, 255}, 5);
  cv::rectangle(*img, r, kHighlight, 3);
  const cv::Point org(r.x, std::max(12, r.y - 6));
  cv::putText(*img, label, org, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 3);
  cv::putText(*img, label, org, cv::FONT_HERSHEY_SIMPLEX, 0.5, kHighlight, 1);
}

cv::Rect RectOf(const core::BoxTlwhPx& b) {
  return {static_cast<int>(std::lround(b.x)), static_cast<int>(std::lround(b.y)),
          static_cast<int>(std::lround(b.w)), static_cast<int>(std::lround(b.h))};
}

}  // namespace

size_t ClipFrame::Bytes() const {
  const size_t pixels = image.empty() ? 0 : image.total() * image.elemSize();
  return pixels + sizeof(core::FrameResult) + result.poses.size() * sizeof(core::Pose3D) +
         (result.tracks.size() + result.detections.size()) * sizeof(core::Track) +
         result.pedestrians.size() * 512 +
         (result.warnings.size() + result.active_warnings.size()) * sizeof(core::WarningEvent);
}

FrameRing::FrameRing(size_t max_frames, size_t max_bytes)
    : max_frames_(std::max<size_t>(max_frames, 1)), max_bytes_(max_bytes) {}

void FrameRing::Push(ClipFramePtr f) {
  bytes_ += f->Bytes();
  frames_.push_back(std::move(f));
  while (frames_.size() > 1 && (frames_.size() > max_frames_ || bytes_ > max_bytes_)) {
    bytes_ -= frames_.front()->Bytes();
    frames_.pop_front();
    ++evicted_;
  }
}

std::vector<ClipFramePtr> FrameRing::Since(int64_t t_us) const {
  std::vector<ClipFramePtr> out;
  for (const auto& f : frames_)
    if (f->result.t_us >= t_us) out.push_back(f);
  return out;
}

namespace {
size_t RingFrames(const ClipWriterConfig& c) {
  return static_cast<size_t>(std::ceil((c.pre_s + c.ring_extra_s) * std::max(c.fps, 1.0))) + 1;
}
}  // namespace

ClipWriter::ClipWriter(ClipWriterConfig config, Annotator annotator, Gone gone)
    : config_(std::move(config)),
      annotator_(std::move(annotator)),
      gone_(std::move(gone)),
      ring_(RingFrames(config_), static_cast<size_t>(config_.ring_megabytes * kMiB)) {
  queue_max_frames_ = config_.queue_frames > 0 ? config_.queue_frames : 2 * RingFrames(config_);
  queue_max_bytes_ = static_cast<size_t>(
      (config_.queue_megabytes > 0 ? config_.queue_megabytes : config_.ring_megabytes) * kMiB);
  std::error_code ec;
  fs::create_directories(config_.dir, ec);
  if (ec || !fs::is_directory(config_.dir))
    throw core::Error("clips: cannot create the folder '" + config_.dir + "'" +
                      (ec ? ": " + ec.message() : ""));
  // What a kill left half-written goes; the complete clips count towards the cap.
  std::vector<std::pair<fs::file_time_type, std::pair<std::string, int64_t>>> found;
  for (const auto& e : fs::directory_iterator(config_.dir, ec)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file()) continue;
    if (EndsWith(name, kPartSuffix)) {
      fs::remove(e.path(), ec);
    } else if (EndsWith(name, ".mp4")) {
      found.push_back({e.last_write_time(ec), {name, static_cast<int64_t>(e.file_size(ec))}});
    }
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> deleted;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [t, f] : found) {
      kept_bytes_ += f.second;
      kept_.push_back(f);
    }
    deleted = ApplyCap();
  }
  if (gone_)
    for (const auto& name : deleted) gone_(name);
  worker_ = std::thread([this] { Loop(); });
}

ClipWriter::~ClipWriter() { Close(); }

std::string ClipWriter::PartPath(const std::string& name) const {
  const std::string stem = EndsWith(name, ".mp4") ? name.substr(0, name.size() - 4) : name;
  return config_.dir + "/" + stem + kPartSuffix;
}

bool ClipWriter::Enqueue(uint64_t key, Kind kind, ClipFramePtr frame) {
  const size_t bytes = frame ? frame->Bytes() : 0;
  std::unique_lock<std::mutex> lock(mu_);
  auto room = [&] {
    return queue_.empty() ||
           (queue_.size() < queue_max_frames_ && queued_bytes_ + bytes <= queue_max_bytes_);
  };
  if (kind == Kind::kFrame && !room()) {
    if (!config_.block_when_full) return false;
    changed_.wait(lock, room);
  }
  queue_.push_back({key, kind, std::move(frame), bytes});
  queued_bytes_ += bytes;
  changed_.notify_all();
  return true;
}

void ClipWriter::Push(const cv::Mat& image, const core::FrameResult& result) {
  if (closed_) return;
  auto f = std::make_shared<ClipFrame>();
  f->image = image.clone();
  f->result = result;
  ClipFramePtr frame = f;
  ring_.Push(frame);
  const int64_t t = result.t_us;
  std::vector<uint64_t> done, full;
  for (auto& [key, o] : open_) {
    const bool past_end = o.end_t_us >= 0 && t > o.end_t_us + Us(config_.post_s);
    const bool too_long = t - o.first_t_us > Us(config_.max_clip_s);
    if (past_end || too_long) {
      done.push_back(key);
    } else if (!Enqueue(key, Kind::kFrame, frame)) {
      full.push_back(key);
    }
  }
  for (uint64_t key : done) Finish(key);
  for (uint64_t key : full) Drop(key);
}

bool ClipWriter::Start(uint64_t key, ClipSpec spec) {
  if (closed_ || !used_keys_.insert(key).second) return false;
  const int64_t from = spec.start_t_us - Us(config_.pre_s);
  std::vector<ClipFramePtr> pre = ring_.Since(from);
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.started;
    started_.insert(key);
    // The ring lost frames the pre-roll wanted (its byte bound, or a slow start of the source
    // does not count: nothing was evicted then).
    if (ring_.Evicted() > 0 &&
        (pre.empty() || pre.front()->result.t_us - from > Us(1.0 / std::max(config_.fps, 1.0))))
      ++stats_.preroll_short;
    Job job;
    job.spec = std::move(spec);
    job.annotator = annotator_;
    jobs_.emplace(key, std::move(job));
  }
  Open o;
  o.first_t_us = pre.empty() ? from : pre.front()->result.t_us;
  open_[key] = o;
  for (auto& f : pre) {
    if (!Enqueue(key, Kind::kFrame, f)) {
      Drop(key);
      break;
    }
  }
  return true;
}

void ClipWriter::End(uint64_t key, int64_t end_t_us) {
  auto it = open_.find(key);
  if (it != open_.end() && it->second.end_t_us < 0) it->second.end_t_us = end_t_us;
}

bool ClipWriter::Alive(uint64_t key) const {
  std::lock_guard<std::mutex> lock(mu_);
  return started_.count(key) && !dead_.count(key);
}

void ClipWriter::Drop(uint64_t key) {
  open_.erase(key);
  std::string name;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.dropped_queue_full;
    dead_.insert(key);
    auto it = jobs_.find(key);
    if (it != jobs_.end()) name = it->second.spec.name;
  }
  Enqueue(key, Kind::kAbort, nullptr);
  if (gone_ && !name.empty()) gone_(name);
}

void ClipWriter::Finish(uint64_t key) {
  open_.erase(key);
  Enqueue(key, Kind::kFinish, nullptr);
}

void ClipWriter::Close() {
  if (closed_) return;
  closed_ = true;
  std::vector<uint64_t> keys;
  for (const auto& [key, o] : open_) keys.push_back(key);
  for (uint64_t key : keys) Finish(key);
  {
    std::lock_guard<std::mutex> lock(mu_);
    closing_ = true;
    changed_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
}

ClipWriterStats ClipWriter::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  ClipWriterStats s = stats_;
  s.kept_clips = static_cast<int64_t>(kept_.size());
  s.kept_bytes = kept_bytes_;
  s.ring_max_frames = RingFrames(config_);
  s.ring_max_bytes = static_cast<size_t>(config_.ring_megabytes * kMiB);
  return s;
}

void ClipWriter::Loop() {
  for (;;) {
    Item item;
    Job* job = nullptr;
    {
      std::unique_lock<std::mutex> lock(mu_);
      changed_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;
      item = std::move(queue_.front());
      queue_.pop_front();
      queued_bytes_ -= item.bytes;
      changed_.notify_all();
      auto it = jobs_.find(item.key);
      if (it != jobs_.end()) job = &it->second;
    }
    if (!job) continue;
    if (item.kind == Kind::kFrame) {
      if (!job->failed) WriteFrame(item.key, *job, *item.frame);
    } else if (item.kind == Kind::kFinish && !job->failed) {
      Complete(item.key, *job);
    } else {
      Discard(item.key, *job, false);
    }
  }
}

void ClipWriter::WriteFrame(uint64_t key, Job& job, const ClipFrame& f) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  try {
    if (!job.writer) {
      job.writer = std::make_unique<cv::VideoWriter>();
      const std::string& c = config_.fourcc;
      job.writer->open(PartPath(job.spec.name), cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]),
                       config_.fps, config_.size);
      // An OpenCV without an H.264 encoder: MPEG-4 Part 2, which players other than browsers
      // read (the clip is still the record).
      if (!job.writer->isOpened() && c != "mp4v") {
        job.writer->open(PartPath(job.spec.name), cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                         config_.fps, config_.size);
      }
      if (!job.writer->isOpened()) throw core::Error("cannot open a video writer");
    }
    cv::Mat img = f.image.clone();
    BlurFaces(img, f.result, config_.privacy);
    const core::FrameResult& r = f.result;
    job.annotator.Draw(r, "frame " + std::to_string(r.frame_index) + "  " + job.spec.caption, &img);
    for (const core::Track& t : r.tracks) {
      if (t.id == job.spec.pedestrian_id && !core::IsVehicle(t.cls))
        Mark(&img, RectOf(t.box), "pedestrian");
      else if (t.id == job.spec.vehicle_id && core::IsVehicle(t.cls))
        Mark(&img, RectOf(t.box), "vehicle");
    }
    for (const core::GroundVehicle& v : r.vehicles) {
      if (v.id != job.spec.vehicle_id || !v.from_obu || !config_.ground_to_px) continue;
      const cv::Point2d px = config_.ground_to_px(v.position_m);
      if (std::isfinite(px.x) && std::isfinite(px.y)) {
        const cv::Point p(static_cast<int>(px.x), static_cast<int>(px.y));
        cv::circle(img, p, 18, {255, 255, 255}, 5);
        cv::circle(img, p, 18, kHighlight, 3);
        cv::putText(img, "vehicle", p + cv::Point(20, 0), cv::FONT_HERSHEY_SIMPLEX, 0.5, kHighlight,
                    1);
      }
    }
    if (img.size() != config_.size) cv::resize(img, img, config_.size);
    job.writer->write(img);
    ++job.frames;
  } catch (const std::exception& e) {
    error = e.what();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.encode_s += s;
    if (error.empty()) ++stats_.frames_written;
  }
  if (!error.empty()) {
    spdlog::warn("clips: {} failed: {}", job.spec.name, error);
    Discard(key, job, true);
  }
}

void ClipWriter::Complete(uint64_t key, Job& job) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!job.writer) {  // no frame at all
    Discard(key, job, true);
    return;
  }
  job.writer->release();
  const std::string part = PartPath(job.spec.name), final_path = config_.dir + "/" + job.spec.name;
  std::error_code ec;
  fs::rename(part, final_path, ec);
  const int64_t bytes = ec ? 0 : static_cast<int64_t>(fs::file_size(final_path, ec));
  if (ec) {
    spdlog::warn("clips: {} not completed: {}", final_path, ec.message());
    Discard(key, job, true);
    return;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::debug("clips: {} ({} frames, {} bytes)", final_path, job.frames, bytes);
  std::vector<std::string> deleted;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.encode_s += s;
    ++stats_.finished;
    stats_.bytes_written += bytes;
    kept_.emplace_back(job.spec.name, bytes);
    kept_bytes_ += bytes;
    jobs_.erase(key);  // `job` is gone from here on
    deleted = ApplyCap();
  }
  if (gone_)
    for (const auto& name : deleted) gone_(name);
}

void ClipWriter::Discard(uint64_t key, Job& job, bool failed) {
  if (job.writer) job.writer->release();
  std::error_code ec;
  fs::remove(PartPath(job.spec.name), ec);
  const std::string name = job.spec.name;
  bool tell = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (failed) {
      ++stats_.failed;
      tell = dead_.insert(key).second;  // a drop was told already
    }
    jobs_.erase(key);
  }
  if (tell && gone_) gone_(name);
}

// Under mu_; returns the names deleted (the caller tells gone_ after unlocking).
std::vector<std::string> ClipWriter::ApplyCap() {
  std::vector<std::string> deleted;
  if (config_.max_total_megabytes <= 0) return deleted;
  const int64_t cap = static_cast<int64_t>(config_.max_total_megabytes * kMiB);
  while (!kept_.empty() && kept_bytes_ > cap) {
    const auto [name, bytes] = kept_.front();
    kept_.pop_front();
    kept_bytes_ -= bytes;
    std::error_code ec;
    fs::remove(config_.dir + "/" + name, ec);
    ++stats_.deleted_by_cap;
    deleted.push_back(name);
  }
  return deleted;
}

}  // namespace p2cws::io
