#include "pipeline/detect_ahead.h"

#include <utility>

#include "core/error.h"
#include "core/system.h"

namespace p2cws::pipeline {

DetectAhead::DetectAhead(Pipeline* pipeline, bool pose_helper) : pipeline_(pipeline) {
  if (pipeline_ == nullptr) throw core::Error("DetectAhead: no pipeline");
  next_sequence_ = pipeline_->NextSequence();
  if (pose_helper) pipeline_->EnablePoseHelper();
  helper_ = std::thread([this] { HelperLoop(); });
}

DetectAhead::~DetectAhead() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  pipeline_->StopHelpers();  // a HelpPose() waiting for a frame nobody will finish returns
  helper_.join();
}

void DetectAhead::Push(core::Frame frame) {
  auto e = std::make_shared<Entry>();
  e->pushed_steady_us = core::SteadyMicros();
  if (!frame.image_bgr.empty()) e->sequence = next_sequence_++;
  e->frame = std::move(frame);
  {
    std::lock_guard<std::mutex> lock(mu_);
    pending_.push_back(e);
    to_detect_.push_back(std::move(e));
  }
  cv_.notify_all();
}

size_t DetectAhead::Pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  return pending_.size();
}

bool DetectAhead::FrontReady() const {
  std::lock_guard<std::mutex> lock(mu_);
  return !pending_.empty() && pending_.front()->detected;
}

void DetectAhead::SetOnDetected(std::function<void()> f) {
  std::lock_guard<std::mutex> lock(mu_);
  on_detected_ = std::move(f);
}

DetectAhead::Result DetectAhead::Next(const std::function<void(const core::Frame&)>& before) {
  std::shared_ptr<Entry> e;
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (pending_.empty()) throw core::Error("DetectAhead::Next: no frame pending");
    e = pending_.front();
    cv_.wait(lock, [&] { return e->detected; });
    pending_.pop_front();
  }
  if (before) before(e->frame);
  Result out;
  out.result = pipeline_->Finish(e->frame, std::move(e->outcome));
  out.frame = std::move(e->frame);
  out.pushed_steady_us = e->pushed_steady_us;
  return out;
}

void DetectAhead::HelperLoop() {
  while (true) {
    std::shared_ptr<Entry> e;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !to_detect_.empty(); });
      if (stop_) return;
      e = to_detect_.front();
      to_detect_.pop_front();
    }
    // Detect() catches the detector's exceptions into the outcome; nothing else throws here.
    Pipeline::DetectOutcome outcome = pipeline_->Detect(e->frame, e->sequence);
    std::function<void()> notify;
    {
      std::lock_guard<std::mutex> lock(mu_);
      e->outcome = std::move(outcome);
      e->detected = true;
      notify = on_detected_;
    }
    cv_.notify_all();
    if (notify) notify();
    // Meanwhile the caller is finishing the frame before this one: share its pose crops.
    if (e->sequence > 0) pipeline_->HelpPose(e->sequence - 1);
  }
}

}  // namespace p2cws::pipeline
