// SORT as published (Bewley et al. 2016; the behaviour of sort.py, re-implemented):
//   predict every track -> associate (IoU, optimal assignment) -> update matched ->
//   spawn a track per unmatched detection -> report and prune.
// Its quirks are kept on purpose, because "SORT" numbers are only comparable if they are:
//  * a track is reported in an update only if it was matched in it and its streak of consecutive
//    matches after creation is >= min_hits, or while the tracker has run <= min_hits updates;
//    any miss resets the streak, so a re-found track is hidden again for min_hits updates;
//  * assignment maximises total IoU over all pairs and then drops pairs below iou_threshold
//    (unless the thresholded pairs are already one-to-one, which are then taken directly);
//  * a track whose predicted box degenerates (sort.py: NaN) is removed.
#include <algorithm>

#include "track/linear_assignment.h"
#include "track/track_internal.h"

namespace p2cws::track::internal {
namespace {

using core::TrackState;

class SortTracker final : public Tracker {
 public:
  SortTracker(const TrackerConfig& config, TrackIdSource* ids)
      : config_(config), ids_(ids != nullptr ? ids : &own_ids_) {}

  std::vector<core::Track> Update(const std::vector<core::Detection>& detections,
                                  int64_t t_us) override;
  std::vector<core::Track> Predict(int64_t t_us) const override;
  const TrackerStats& stats() const override { return stats_; }
  const TrackerConfig& config() const override { return config_; }

 private:
  // Pairs (detection index, slot index) per SORT's association rule.
  std::vector<std::pair<int, int>> Associate(const std::vector<const core::Detection*>& dets,
                                             const std::vector<core::BoxTlwhPx>& boxes) const;

  TrackerConfig config_;
  TrackIdSource own_ids_;
  TrackIdSource* ids_;
  TrackerStats stats_;
  FrameClock clock_;
  int64_t frame_count_ = 0;
  std::vector<TrackSlot> slots_;
};

std::vector<std::pair<int, int>> SortTracker::Associate(
    const std::vector<const core::Detection*>& dets,
    const std::vector<core::BoxTlwhPx>& boxes) const {
  std::vector<std::pair<int, int>> pairs;
  const int nd = static_cast<int>(dets.size()), nt = static_cast<int>(boxes.size());
  if (nd == 0 || nt == 0) return pairs;
  const std::vector<double> iou = IouMatrix(dets, boxes);
  const float thr = config_.iou_threshold;

  // Shortcut of sort.py: if every detection and every track has at most one pair above the
  // threshold (and there is at least one), those pairs are the matching.
  std::vector<int> row_count(nd, 0), col_count(nt, 0);
  int above = 0;
  for (int i = 0; i < nd; ++i) {
    for (int j = 0; j < nt; ++j) {
      if (iou[i * nt + j] > thr) {
        ++row_count[i];
        ++col_count[j];
        ++above;
      }
    }
  }
  const bool one_to_one = above > 0 && *std::max_element(row_count.begin(), row_count.end()) == 1 &&
                          *std::max_element(col_count.begin(), col_count.end()) == 1;
  if (one_to_one) {
    for (int i = 0; i < nd; ++i) {
      for (int j = 0; j < nt; ++j) {
        if (iou[i * nt + j] > thr) pairs.emplace_back(i, j);
      }
    }
    return pairs;
  }
  // sort.py: linear_assignment(-iou) over all pairs, i.e. the maximum total IoU matching.
  const std::vector<double> weight(iou.begin(), iou.end());
  const Assignment a = SolveMaxWeightAssignment(weight, nd, nt);
  for (int i = 0; i < nd; ++i) {
    const int j = a.row_to_col[i];
    if (j >= 0 && !(iou[i * nt + j] < thr)) pairs.emplace_back(i, j);
  }
  return pairs;
}

std::vector<core::Track> SortTracker::Update(const std::vector<core::Detection>& detections,
                                             int64_t t_us) {
  ++stats_.updates;
  stats_.detections += static_cast<int64_t>(detections.size());
  const std::vector<core::Detection> valid = ValidDetections(detections, &stats_);
  const double dt = clock_.Advance(t_us, config_.frame_rate_hz, &stats_);
  ++frame_count_;
  std::vector<core::Track> out;

  // 1. Predict; drop tracks whose box degenerated.
  std::vector<TrackSlot> kept;
  kept.reserve(slots_.size());
  for (auto& s : slots_) {
    s.kf.Predict(dt);
    ++s.age;
    if (s.time_since_update > 0) s.hit_streak = 0;
    ++s.time_since_update;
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

  // 2. Associate.
  std::vector<const core::Detection*> dets;
  dets.reserve(valid.size());
  for (const auto& d : valid) dets.push_back(&d);
  std::vector<core::BoxTlwhPx> boxes;
  for (const auto& s : slots_) boxes.push_back(s.kf.Box());
  const auto pairs = Associate(dets, boxes);

  // 3. Update matched tracks.
  std::vector<char> det_used(dets.size(), 0);
  for (const auto& [i, j] : pairs) {
    TrackSlot& s = slots_[j];
    s.kf.Update(dets[i]->box);
    s.time_since_update = 0;
    ++s.hits;
    ++s.hit_streak;
    s.score = dets[i]->score;
    s.Vote(*dets[i]);
    det_used[i] = 1;
  }

  // 4. One new track per unmatched detection.
  for (size_t i = 0; i < dets.size(); ++i) {
    if (det_used[i]) continue;
    slots_.emplace_back(ids_->Next(), *dets[i], config_.kalman);
    ++stats_.tracks_created;
  }

  // 5. States, output, pruning.
  kept.clear();
  for (auto& s : slots_) {
    const bool reported = s.time_since_update < 1 &&
                          (s.hit_streak >= config_.min_hits || frame_count_ <= config_.min_hits);
    s.state = reported ? TrackState::kConfirmed
                       : (s.time_since_update > 0 ? TrackState::kLost : TrackState::kTentative);
    if (s.time_since_update > config_.max_age) {
      s.state = TrackState::kRemoved;
      ++stats_.tracks_removed;
      out.push_back(s.ToTrack(s.kf.Box(), config_.frame_rate_hz));
      continue;
    }
    out.push_back(s.ToTrack(s.kf.Box(), config_.frame_rate_hz));
    kept.push_back(std::move(s));
  }
  slots_.swap(kept);
  SortById(&out);
  return out;
}

std::vector<core::Track> SortTracker::Predict(int64_t t_us) const {
  return PredictSlots(slots_, clock_.FramesSince(t_us, config_.frame_rate_hz),
                      config_.frame_rate_hz);
}

}  // namespace

std::unique_ptr<Tracker> CreateSortTracker(const TrackerConfig& config, TrackIdSource* ids) {
  return std::make_unique<SortTracker>(config, ids);
}

}  // namespace p2cws::track::internal
