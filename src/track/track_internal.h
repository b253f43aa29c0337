// Private to src/track: the per-track record and helpers shared by the SORT and default
// trackers.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/types.h"
#include "track/kalman_box_filter.h"
#include "track/tracker.h"

namespace p2cws::track::internal {

struct TrackSlot {
  TrackSlot(int id_, const core::Detection& d, const KalmanBoxConfig& kf_config)
      : id(id_), kf(d.box, kf_config), score(d.score) {
    Vote(d);
  }

  int id;
  KalmanBoxFilter kf;
  core::TrackState state = core::TrackState::kTentative;
  float score;  // of the last matched detection
  // Default tracker: matches since its first detection >= new_track_score (0 at that one), -1
  // before one; a tentative track is confirmed when this reaches min_hits.
  int since_confident = -1;
  int hits = 1;               // matched detections, the creating one included
  int hit_streak = 0;         // consecutive matched updates after creation (SORT's hit_streak)
  int age = 0;                // updates since creation
  int time_since_update = 0;  // updates since the last match
  std::array<float, core::kNumObjectClasses> class_votes{};  // summed detection scores

  void Vote(const core::Detection& d) {
    class_votes[static_cast<int>(d.cls)] += d.score > 0 ? d.score : 1e-3f;
  }
  core::ObjectClass Class() const;
  // `box` is the box to report (the filter's, or a prediction of it).
  core::Track ToTrack(const core::BoxTlwhPx& box, double frame_rate_hz) const;
};

// Converts t_us into nominal frames since the previous update; counts anomalies.
class FrameClock {
 public:
  // Returns dt in frames of `rate_hz` (1 for the first call and for non-increasing times).
  double Advance(int64_t t_us, double rate_hz, TrackerStats* stats);
  double FramesSince(int64_t t_us, double rate_hz) const;  // for Predict(); >= 0
  bool started() const { return started_; }

 private:
  bool started_ = false;
  int64_t last_t_us_ = 0;
};

// Keeps only detections a tracker can use (finite, non-empty box; finite score).
std::vector<core::Detection> ValidDetections(const std::vector<core::Detection>& in,
                                             TrackerStats* stats);

// IoU of every detection (rows) with every track box (columns).
std::vector<double> IouMatrix(const std::vector<const core::Detection*>& dets,
                              const std::vector<core::BoxTlwhPx>& boxes);

// Every slot's box extrapolated by dt frames (Tracker::Predict of both trackers).
std::vector<core::Track> PredictSlots(const std::vector<TrackSlot>& slots, double dt,
                                      double frame_rate_hz);
// Tracker output order: increasing id.
void SortById(std::vector<core::Track>* tracks);

std::unique_ptr<Tracker> CreateSortTracker(const TrackerConfig& config, TrackIdSource* ids);
std::unique_ptr<Tracker> CreateDefaultTracker(const TrackerConfig& config, TrackIdSource* ids);

}  // namespace p2cws::track::internal
