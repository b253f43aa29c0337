// The default tracker: SORT's filter and IoU cost with ByteTrack's association order.
// Per update:
//   1. predict every track (tentative, confirmed, lost);
//   2. first pass: high-score detections vs confirmed and lost tracks (iou_threshold);
//   3. second pass: low-score detections vs the confirmed tracks still unmatched
//      (low_iou_threshold); lost tracks are not offered low-score boxes (too easy to latch on
//      clutter);
//   4. third pass: remaining high-score detections vs tentative tracks
//      (tentative_iou_threshold);
//   5. update matched tracks: a lost track that is matched is confirmed again with its old id,
//      a tentative one is confirmed after min_hits consecutive matches;
//   6. unmatched: confirmed -> lost; tentative -> removed; lost for > max_age -> removed;
//   7. spawn tentative tracks from the remaining detections with score >= StartScore()
//      (tentative_start_score, default new_track_score); confirmation (step 5) counts min_hits
//      from the track's first detection >= new_track_score.
// Every pass is an optimal assignment (max pairs, then min total 1 - IoU) over the gated pairs.
#include <algorithm>
#include <limits>

#include "track/linear_assignment.h"
#include "track/track_internal.h"

namespace p2cws::track::internal {
namespace {

using core::TrackState;

class DefaultTracker final : public Tracker {
 public:
  DefaultTracker(const TrackerConfig& config, TrackIdSource* ids)
      : config_(config), ids_(ids != nullptr ? ids : &own_ids_) {}

  std::vector<core::Track> Update(const std::vector<core::Detection>& detections,
                                  int64_t t_us) override;
  std::vector<core::Track> Predict(int64_t t_us) const override;
  const TrackerStats& stats() const override { return stats_; }
  const TrackerConfig& config() const override { return config_; }

 private:
  // Matches detections `dets` (indices into dets_) that are still free to tracks `tracks`
  // (indices into slots_) that are still free, with IoU >= min_iou; applies the updates.
  void MatchPass(const std::vector<int>& dets, const std::vector<int>& tracks, float min_iou);

  TrackerConfig config_;
  TrackIdSource own_ids_;
  TrackIdSource* ids_;
  TrackerStats stats_;
  FrameClock clock_;
  bool first_update_ = true;
  std::vector<TrackSlot> slots_;
  // Per-update scratch, kept to avoid reallocations.
  std::vector<core::Detection> dets_;
  std::vector<char> det_used_, slot_matched_;
  std::vector<core::BoxTlwhPx> boxes_;
  std::vector<double> cost_;
};

void DefaultTracker::MatchPass(const std::vector<int>& dets, const std::vector<int>& tracks,
                               float min_iou) {
  std::vector<int> free_dets, free_tracks;
  for (int i : dets) {
    if (!det_used_[i]) free_dets.push_back(i);
  }
  for (int j : tracks) {
    if (!slot_matched_[j]) free_tracks.push_back(j);
  }
  const int nd = static_cast<int>(free_dets.size()), nt = static_cast<int>(free_tracks.size());
  if (nd == 0 || nt == 0) return;
  cost_.assign(static_cast<size_t>(nd) * nt, std::numeric_limits<double>::infinity());
  for (int a = 0; a < nd; ++a) {
    for (int b = 0; b < nt; ++b) {
      const double iou = core::Iou(dets_[free_dets[a]].box, boxes_[free_tracks[b]]);
      if (iou >= min_iou) cost_[static_cast<size_t>(a) * nt + b] = 1.0 - iou;
    }
  }
  const Assignment asg = SolveSparseAssignment(cost_, nd, nt);
  for (int a = 0; a < nd; ++a) {
    const int b = asg.row_to_col[a];
    if (b < 0) continue;
    const core::Detection& d = dets_[free_dets[a]];
    TrackSlot& s = slots_[free_tracks[b]];
    s.kf.Update(d.box);
    s.time_since_update = 0;
    ++s.hits;
    ++s.hit_streak;
    s.score = d.score;
    if (s.since_confident >= 0) {
      ++s.since_confident;
    } else if (d.score >= config_.new_track_score) {
      s.since_confident = 0;
    }
    s.Vote(d);
    // A lost track is confirmed again at once; a tentative one after min_hits matches counted
    // from its first detection >= new_track_score (so a track started earlier, from a lower
    // score, is confirmed exactly when one started by that detection would be).
    if (s.state == TrackState::kLost ||
        (s.state == TrackState::kTentative && s.hit_streak >= config_.min_hits &&
         s.since_confident >= config_.min_hits)) {
      s.state = TrackState::kConfirmed;
    }
    det_used_[free_dets[a]] = 1;
    slot_matched_[free_tracks[b]] = 1;
  }
}

std::vector<core::Track> DefaultTracker::Update(const std::vector<core::Detection>& detections,
                                                int64_t t_us) {
  ++stats_.updates;
  stats_.detections += static_cast<int64_t>(detections.size());
  const double dt = clock_.Advance(t_us, config_.frame_rate_hz, &stats_);
  std::vector<core::Track> out;

  // Detections by score band.
  dets_.clear();
  std::vector<int> high, low;
  for (const auto& d : ValidDetections(detections, &stats_)) {
    if (d.score >= config_.high_score) {
      high.push_back(static_cast<int>(dets_.size()));
    } else if (d.score >= config_.low_score) {
      low.push_back(static_cast<int>(dets_.size()));
    } else {
      ++stats_.dropped_low_score;
      continue;
    }
    dets_.push_back(d);
  }
  det_used_.assign(dets_.size(), 0);

  // 1. Predict.
  std::vector<TrackSlot> kept;
  kept.reserve(slots_.size());
  for (auto& s : slots_) {
    s.kf.Predict(dt);
    ++s.age;
    ++s.time_since_update;
    if (s.time_since_update > 1) s.hit_streak = 0;
    if (!s.kf.Box().Valid()) {
      ++stats_.tracks_degenerate;
      ++stats_.tracks_removed;
      s.state = TrackState::kRemoved;
      out.push_back(s.ToTrack(s.kf.Box(), config_.frame_rate_hz));
      continue;
    }
    kept.push_back(std::move(s));
  }
  slots_.swap(kept);
  boxes_.clear();
  for (const auto& s : slots_) boxes_.push_back(s.kf.Box());
  slot_matched_.assign(slots_.size(), 0);

  std::vector<int> active, confirmed, tentative;  // active = confirmed + lost
  for (int j = 0; j < static_cast<int>(slots_.size()); ++j) {
    const TrackState st = slots_[j].state;
    if (st == TrackState::kTentative) {
      tentative.push_back(j);
    } else {
      active.push_back(j);
      if (st == TrackState::kConfirmed) confirmed.push_back(j);
    }
  }
  // 2.-4. The three passes.
  MatchPass(high, active, config_.iou_threshold);
  MatchPass(low, confirmed, config_.low_iou_threshold);
  MatchPass(high, tentative, config_.tentative_iou_threshold);

  // 6. Unmatched tracks.
  kept.clear();
  for (size_t j = 0; j < slots_.size(); ++j) {
    TrackSlot& s = slots_[j];
    if (!slot_matched_[j]) {
      if (s.state == TrackState::kConfirmed) {
        s.state = TrackState::kLost;
        s.kf.FreezeArea();
      }
      if (s.state == TrackState::kTentative || s.time_since_update > config_.max_age) {
        s.state = TrackState::kRemoved;
        ++stats_.tracks_removed;
        out.push_back(s.ToTrack(s.kf.Box(), config_.frame_rate_hz));
        continue;
      }
    }
    out.push_back(s.ToTrack(s.kf.Box(), config_.frame_rate_hz));
    kept.push_back(std::move(s));
  }
  slots_.swap(kept);

  // 7. New tracks.
  for (int i : high) {
    if (det_used_[i] || dets_[i].score < config_.StartScore()) continue;
    slots_.emplace_back(ids_->Next(), dets_[i], config_.kalman);
    ++stats_.tracks_created;
    TrackSlot& s = slots_.back();
    if (dets_[i].score >= config_.new_track_score) s.since_confident = 0;
    if (((first_update_ && config_.confirm_first_update) || config_.min_hits <= 0) &&
        s.since_confident == 0) {
      s.state = TrackState::kConfirmed;
    }
    out.push_back(s.ToTrack(s.kf.Box(), config_.frame_rate_hz));
  }
  first_update_ = false;
  SortById(&out);
  return out;
}

std::vector<core::Track> DefaultTracker::Predict(int64_t t_us) const {
  return PredictSlots(slots_, clock_.FramesSince(t_us, config_.frame_rate_hz),
                      config_.frame_rate_hz);
}

}  // namespace

std::unique_ptr<Tracker> CreateDefaultTracker(const TrackerConfig& config, TrackIdSource* ids) {
  return std::make_unique<DefaultTracker>(config, ids);
}

}  // namespace p2cws::track::internal
