#include "runner/runtime.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "core/error.h"
#include "core/log_throttle.h"
#include "core/system.h"

namespace p2cws::runner {
namespace {

core::LogThrottle& Throttle() {
  static core::LogThrottle t(5, 60);
  return t;
}

void TrimWindow(std::deque<int64_t>* times, int64_t now_us, double window_s) {
  const int64_t cut = now_us - static_cast<int64_t>(window_s * 1e6);
  while (!times->empty() && times->front() < cut) times->pop_front();
}

double Rate(const std::deque<int64_t>& times, double window_s) {
  if (times.size() < 2) return 0;
  const double span_s = static_cast<double>(times.back() - times.front()) / 1e6;
  return span_s > 0 ? static_cast<double>(times.size() - 1) / std::min(span_s, window_s) : 0;
}

}  // namespace

std::unique_ptr<Runtime> Runtime::Start(const RuntimeConfig& config,
                                        std::unique_ptr<io::VideoSource> source, ProcessFn process,
                                        std::vector<SinkFn> sinks) {
  return Start(config, std::move(source), std::move(process), std::move(sinks), std::nullopt);
}

std::unique_ptr<Runtime> Runtime::Start(const RuntimeConfig& config,
                                        std::unique_ptr<io::VideoSource> source, ProcessFn process,
                                        std::vector<SinkFn> sinks,
                                        std::optional<StagedProcess> staged) {
  if (!source) throw core::Error("runtime: no video source");
  if (!process && !staged) throw core::Error("runtime: no process function");
  if (config.publish_queue == 0) throw core::Error("runtime: 'publish_queue' must be >= 1");
  if (config.latency_window == 0) throw core::Error("runtime: 'latency_window' must be >= 1");
  if (!(config.fps_window_s > 0)) throw core::Error("runtime: 'fps_window_s' must be > 0");
  std::unique_ptr<Runtime> rt(new Runtime());
  rt->config_ = config;
  rt->source_ = std::move(source);
  rt->process_ = std::move(process);
  rt->sinks_ = std::move(sinks);
  rt->staged_ = std::move(staged);
  if (rt->staged_ && rt->staged_->set_notify) {
    rt->staged_->set_notify([r = rt.get()] {
      std::lock_guard<std::mutex> lock(r->mu_);
      r->cv_.notify_all();
    });
  }
  rt->stats_.running = true;
  rt->publisher_ = std::thread([r = rt.get()] { r->PublishLoop(); });
  if (rt->staged_)
    rt->worker_ = std::thread([r = rt.get()] { r->StagedWorkerLoop(); });
  else
    rt->worker_ = std::thread([r = rt.get()] { r->WorkerLoop(); });
  rt->capture_ = std::thread([r = rt.get()] { r->CaptureLoop(); });
  return rt;
}

std::unique_ptr<Runtime> Runtime::Start(const RuntimeConfig& config,
                                        std::unique_ptr<io::VideoSource> source,
                                        StagedProcess staged, std::vector<SinkFn> sinks) {
  if (!staged.start || !staged.pending || !staged.ready || !staged.finish)
    throw core::Error("runtime: incomplete staged process");
  if (staged.depth == 0) throw core::Error("runtime: staged depth must be >= 1");
  return Start(config, std::move(source), nullptr, std::move(sinks), std::move(staged));
}

Runtime::~Runtime() { Stop(); }

void Runtime::CaptureLoop() {
  core::Frame frame;
  int64_t n = 0;
  while (!stop_ && (config_.max_frames < 0 || n < config_.max_frames) && source_->Read(&frame)) {
    ++n;
    if (frame.arrival_steady_us == 0) frame.arrival_steady_us = core::SteadyMicros();
    std::unique_lock<std::mutex> lock(mu_);
    ++stats_.frames_in;
    in_times_us_.push_back(frame.arrival_steady_us);
    TrimWindow(&in_times_us_, frame.arrival_steady_us, config_.fps_window_s);
    if (!config_.live) {
      cv_.wait(lock, [&] { return !slot_ || stop_; });
      if (stop_) break;
    } else if (slot_) {
      ++stats_.dropped_capture;  // the worker is busy: only the newest frame matters
    }
    slot_ = std::move(frame);
    frame = core::Frame();
    cv_.notify_all();
  }
  std::lock_guard<std::mutex> lock(mu_);
  capture_done_ = true;
  cv_.notify_all();
}

void Runtime::WorkerLoop() {
  while (true) {
    core::Frame frame;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return slot_ || capture_done_ || stop_; });
      if (!slot_) break;  // capture finished (or stopped) and nothing left
      frame = std::move(*slot_);
      slot_.reset();
      cv_.notify_all();
    }
    ProcessedFrame p;
    bool ok = true;
    try {
      p.result = process_(frame);
    } catch (const std::exception& e) {
      ok = false;
      if (auto n = Throttle().Allow("process"); n >= 0) {
        spdlog::warn("runtime: frame {} failed: {}{}", frame.index, e.what(), core::Suppressed(n));
      }
    }
    p.done_steady_us = core::SteadyMicros();
    std::unique_lock<std::mutex> lock(mu_);
    if (!ok) {
      ++stats_.process_failures;
      continue;
    }
    p.frame = std::move(frame);
    Done(std::move(p), &lock);
  }
  std::lock_guard<std::mutex> lock(mu_);
  worker_done_ = true;
  cv_.notify_all();
}

void Runtime::Done(ProcessedFrame p, std::unique_lock<std::mutex>* lock) {
  ++stats_.frames_processed;
  stats_.last_processed_steady_us = p.done_steady_us;
  done_times_us_.push_back(p.done_steady_us);
  TrimWindow(&done_times_us_, p.done_steady_us, config_.fps_window_s);
  latencies_ms_.push_back(static_cast<double>(p.done_steady_us - p.frame.arrival_steady_us) / 1e3);
  if (latencies_ms_.size() > config_.latency_window) latencies_ms_.pop_front();
  if (!config_.live) {
    cv_.wait(*lock, [&] { return queue_.size() < config_.publish_queue || stop_; });
  } else if (queue_.size() >= config_.publish_queue) {
    queue_.pop_front();
    ++stats_.dropped_publish;
  }
  queue_.push_back(std::move(p));
  cv_.notify_all();
}

void Runtime::StagedWorkerLoop() {
  StagedProcess& sp = *staged_;
  while (true) {
    std::optional<core::Frame> frame;
    {
      std::unique_lock<std::mutex> lock(mu_);
      bool start = false, finish = false;
      cv_.wait(lock, [&] {
        const size_t pending = sp.pending();
        start = slot_.has_value() && pending < sp.depth;
        finish = pending >= sp.depth ||
                 (pending > 0 && (sp.ready() || (capture_done_ && !slot_) || stop_));
        return start || finish || (pending == 0 && !slot_ && (capture_done_ || stop_));
      });
      if (!start && !finish) break;  // capture finished (or stopped) and nothing left
      if (start) {
        frame = std::move(*slot_);
        slot_.reset();
        cv_.notify_all();
      }
    }
    if (frame) {
      const int64_t index = frame->index;
      try {
        sp.start(std::move(*frame));
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.process_failures;
        if (auto n = Throttle().Allow("process"); n >= 0)
          spdlog::warn("runtime: frame {} failed: {}{}", index, e.what(), core::Suppressed(n));
      }
      continue;
    }
    try {
      ProcessedFrame p = sp.finish();
      p.done_steady_us = core::SteadyMicros();
      std::unique_lock<std::mutex> lock(mu_);
      Done(std::move(p), &lock);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.process_failures;
      if (auto n = Throttle().Allow("process"); n >= 0)
        spdlog::warn("runtime: finishing a frame failed: {}{}", e.what(), core::Suppressed(n));
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  worker_done_ = true;
  cv_.notify_all();
}

void Runtime::PublishLoop() {
  while (true) {
    ProcessedFrame p;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return !queue_.empty() || worker_done_; });
      if (queue_.empty()) break;
      p = std::move(queue_.front());
      queue_.pop_front();
      cv_.notify_all();
    }
    for (const auto& sink : sinks_) {
      try {
        sink(p);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.sink_failures;
        if (auto n = Throttle().Allow("sink"); n >= 0) {
          spdlog::warn("runtime: publisher failed on frame {}: {}{}", p.frame.index, e.what(),
                       core::Suppressed(n));
        }
      }
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  publish_done_ = true;
  stats_.running = false;
  cv_.notify_all();
}

void Runtime::Stop() {
  stop_ = true;
  if (source_) source_->RequestStop();
  cv_.notify_all();
  for (std::thread* t : {&capture_, &worker_, &publisher_}) {
    if (t->joinable()) t->join();
  }
}

void Runtime::Wait() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return publish_done_; });
}

bool Runtime::WaitFor(double seconds) {
  std::unique_lock<std::mutex> lock(mu_);
  return cv_.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return publish_done_; });
}

RuntimeStats Runtime::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  RuntimeStats s = stats_;
  s.fps_in = Rate(in_times_us_, config_.fps_window_s);
  s.fps_processed = Rate(done_times_us_, config_.fps_window_s);
  // A stalled stream has no new stamps: the trailing window decides, not the last burst.
  const int64_t now = core::SteadyMicros();
  const int64_t window_us = static_cast<int64_t>(config_.fps_window_s * 1e6);
  if (in_times_us_.empty() || now - in_times_us_.back() > window_us) s.fps_in = 0;
  if (done_times_us_.empty() || now - done_times_us_.back() > window_us) s.fps_processed = 0;
  if (!latencies_ms_.empty()) {
    std::vector<double> v(latencies_ms_.begin(), latencies_ms_.end());
    std::sort(v.begin(), v.end());
    auto q = [&](double f) { return v[std::min(v.size() - 1, static_cast<size_t>(f * v.size()))]; };
    s.latency_p50_ms = q(0.5);
    s.latency_p99_ms = q(0.99);
    s.latency_max_ms = v.back();
  }
  s.source_state = source_->State();
  return s;
}

bool Runtime::Progressing(double within_s) const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_.last_processed_steady_us > 0 &&
         core::SteadyMicros() - stats_.last_processed_steady_us <=
             static_cast<int64_t>(within_s * 1e6);
}

}  // namespace p2cws::runner
