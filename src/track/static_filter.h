// Static "persons": detector tracks of the person class that do not move for a long time and never
// give a confident pose — a litter bin, a bollard, a sign post (docs/TRACKING.md, "Static
// objects"). They stay in the tracker (a real person standing still must keep its id) but are no
// pedestrian for the scene and warning stages, until they move.
//
//   track::StaticFilter still(track::StaticFilterConfig{});
//   for (each frame) for (each matched person track t) {
//     const bool is_static = still.Update(t.id, t_us, t.box, pose_attempted, pose_confident);
//   }
//   still.Forget(id);   // when the tracker removes the track
//
// The rule, per track: the foot point (bottom centre of the box) is anchored when the track
// starts and re-anchored whenever it moves more than `max_drift_box_h` box heights from the
// anchor (that frame it is a pedestrian again: "the moment it moves"). A track is static when it
// has stayed within that radius for at least `min_still_s`, the pose estimator has been run on it
// at least `min_pose_attempts` times in that period and never gave a confident pose. A track the
// pose estimator never ran on (too small, over the pose budget) is never static: without a pose
// nothing tells a bin from a far person who waits.
//
// Bad input (a non-finite or empty box, time going back) is counted in stats() and skipped; no
// call throws. One thread at a time.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>

#include "core/types.h"

namespace p2cws::track {

struct StaticFilterConfig {
  bool enabled = true;
  // Measured on vtest.avi (docs/TRACKING.md, "Static objects"): the litter bin's foot point
  // stays within 0.04 box heights of where it was first seen for the whole video; people who
  // stand and wait sway 0.15-0.2 box heights, and no person stays within 0.1 for more than 7.2 s.
  double max_drift_box_h = 0.1;
  double min_still_s = 5.0;  // stationary this long
  // Pose runs in the still period, none confident: the bin's BlazePose flag is 0.000 on all 146
  // crops, people's is >= 0.5 on 97-100 % of theirs (median 0.98-1.0).
  int min_pose_attempts = 10;
};

struct StaticFilterStats {
  int64_t updates = 0;
  int64_t rejected = 0;       // non-finite / empty box, time before the track's last update
  int64_t became_static = 0;  // transitions pedestrian -> static
  int64_t moved_again = 0;    // transitions static -> pedestrian
};

class StaticFilter {
 public:
  explicit StaticFilter(StaticFilterConfig config = {}) : config_(config) {}

  // One matched observation of a person track. `pose_attempted`: the pose estimator ran on this
  // frame's box; `pose_confident`: it returned a pose at or above its score gate. Returns whether
  // the track is static after this observation.
  bool Update(int id, int64_t t_us, const core::BoxTlwhPx& box, bool pose_attempted,
              bool pose_confident);
  // The state after the last Update (false for an unknown id).
  bool IsStatic(int id) const;
  void Forget(int id) { tracks_.erase(id); }
  // Drops the tracks last updated before t_us (ids that vanished without a removal).
  void ForgetUnseenSince(int64_t t_us);

  const StaticFilterConfig& config() const { return config_; }
  const StaticFilterStats& stats() const { return stats_; }

 private:
  struct State {
    double anchor_u = 0, anchor_v = 0;  // foot point, px
    int64_t anchor_t_us = 0;
    int64_t last_t_us = 0;
    int pose_attempts = 0;
    bool confident = false;
    bool is_static = false;
  };
  StaticFilterConfig config_;
  StaticFilterStats stats_;
  std::unordered_map<int, State> tracks_;
};

}  // namespace p2cws::track
