#include "track/track_internal.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace p2cws::track {
namespace internal {

core::ObjectClass TrackSlot::Class() const {
  const auto it = std::max_element(class_votes.begin(), class_votes.end());
  return static_cast<core::ObjectClass>(it - class_votes.begin());
}

core::Track TrackSlot::ToTrack(const core::BoxTlwhPx& box, double frame_rate_hz) const {
  core::Track t;
  t.id = id;
  t.cls = Class();
  t.state = state;
  t.box = box;
  t.vx_pxps = kf.RateU() * frame_rate_hz;
  t.vy_pxps = kf.RateV() * frame_rate_hz;
  t.score = score;
  t.hits = hits;
  t.age_frames = age;
  t.frames_since_update = time_since_update;
  return t;
}

double FrameClock::Advance(int64_t t_us, double rate_hz, TrackerStats* stats) {
  double dt = 1.0;
  if (started_) {
    if (t_us > last_t_us_) {
      dt = static_cast<double>(t_us - last_t_us_) * rate_hz * 1e-6;
    } else {
      ++stats->time_not_increasing;
    }
  }
  // Never move the clock backwards: a source whose clock jumps back keeps tracking.
  if (!started_ || t_us > last_t_us_) last_t_us_ = t_us;
  started_ = true;
  return dt;
}

double FrameClock::FramesSince(int64_t t_us, double rate_hz) const {
  if (!started_ || t_us <= last_t_us_) return 0.0;
  return static_cast<double>(t_us - last_t_us_) * rate_hz * 1e-6;
}

std::vector<core::Detection> ValidDetections(const std::vector<core::Detection>& in,
                                             TrackerStats* stats) {
  std::vector<core::Detection> out;
  out.reserve(in.size());
  for (const auto& d : in) {
    if (d.box.Valid() && std::isfinite(d.score)) {
      out.push_back(d);
    } else {
      ++stats->invalid_detections;
    }
  }
  return out;
}

std::vector<double> IouMatrix(const std::vector<const core::Detection*>& dets,
                              const std::vector<core::BoxTlwhPx>& boxes) {
  std::vector<double> iou(dets.size() * boxes.size());
  for (size_t i = 0; i < dets.size(); ++i) {
    for (size_t j = 0; j < boxes.size(); ++j)
      iou[i * boxes.size() + j] = core::Iou(dets[i]->box, boxes[j]);
  }
  return iou;
}

std::vector<core::Track> PredictSlots(const std::vector<TrackSlot>& slots, double dt,
                                      double frame_rate_hz) {
  std::vector<core::Track> out;
  out.reserve(slots.size());
  for (const auto& s : slots) out.push_back(s.ToTrack(s.kf.PredictBox(dt), frame_rate_hz));
  return out;
}

void SortById(std::vector<core::Track>* tracks) {
  std::sort(tracks->begin(), tracks->end(),
            [](const core::Track& a, const core::Track& b) { return a.id < b.id; });
}

}  // namespace internal

const char* TrackerAlgorithmName(TrackerAlgorithm a) {
  return a == TrackerAlgorithm::kSort ? "sort" : "default";
}

TrackerConfig SortTrackerConfig() {
  TrackerConfig c;
  c.algorithm = TrackerAlgorithm::kSort;
  c.iou_threshold = 0.3f;
  c.max_age = 1;
  c.min_hits = 3;
  return c;
}

std::unique_ptr<Tracker> CreateTracker(const TrackerConfig& config, TrackIdSource* ids) {
  ValidateTrackerConfig(config);
  return config.algorithm == TrackerAlgorithm::kSort ? internal::CreateSortTracker(config, ids)
                                                     : internal::CreateDefaultTracker(config, ids);
}

ClassGroup GroupOf(core::ObjectClass c) {
  return core::IsVehicle(c) ? ClassGroup::kVehicle : ClassGroup::kPedestrian;
}

std::unique_ptr<MultiClassTracker> MultiClassTracker::Create(
    const MultiClassTrackerConfig& config) {
  return std::make_unique<MultiClassTracker>(config);
}

MultiClassTracker::MultiClassTracker(const MultiClassTrackerConfig& config)
    : ids_(std::make_unique<TrackIdSource>()) {
  ValidateTrackerConfig(config.pedestrian, "tracker.pedestrian");
  ValidateTrackerConfig(config.vehicle, "tracker.vehicle");
  pedestrian_ = CreateTracker(config.pedestrian, ids_.get());
  vehicle_ = CreateTracker(config.vehicle, ids_.get());
}

std::vector<core::Track> MultiClassTracker::Update(const std::vector<core::Detection>& detections,
                                                   int64_t t_us) {
  for (auto& s : split_) s.clear();
  for (const auto& d : detections) split_[static_cast<int>(GroupOf(d.cls))].push_back(d);
  std::vector<core::Track> out = pedestrian_->Update(split_[0], t_us);
  const std::vector<core::Track> veh = vehicle_->Update(split_[1], t_us);
  out.insert(out.end(), veh.begin(), veh.end());
  return out;
}

std::vector<core::Track> MultiClassTracker::Predict(int64_t t_us) const {
  std::vector<core::Track> out = pedestrian_->Predict(t_us);
  const std::vector<core::Track> veh = vehicle_->Predict(t_us);
  out.insert(out.end(), veh.begin(), veh.end());
  return out;
}

const Tracker& MultiClassTracker::group(ClassGroup g) const {
  return g == ClassGroup::kPedestrian ? *pedestrian_ : *vehicle_;
}

}  // namespace p2cws::track
