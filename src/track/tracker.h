// Multi-object tracking of road users: SORT (Bewley et al. 2016), as the paper uses, and the
// default tracker, which keeps SORT's Kalman filter and IoU cost and adds ByteTrack's second
// association pass for low-score detections (Zhang et al. 2022), lost tracks that are kept and
// re-associated for `max_age` updates, and explicit track states. docs/TRACKING.md has the
// measurements that made it the default.
//
// Inputs:  Update(detections, t_us) with the detections of one frame for one class group
//          (MultiClassTracker splits them) and the frame's time in microseconds; times should
//          increase (a repeated or earlier time is counted in stats() and treated as one frame).
//          Invalid detections (non-finite or empty box, NaN score) are counted and skipped.
// Outputs: every track alive after the update — tentative, confirmed or lost — plus the tracks
//          this update removed (state kRemoved, reported once), in increasing id order. Boxes
//          are the filter's estimate after the update (for lost tracks: the prediction).
//          IsReported() says which ones a MOTChallenge file / a display shows.
// Threads: one thread at a time per tracker object.
//
// Example (YAML; LoadTrackerConfig() below; every key optional):
//   tracker:
//     algorithm: default   # sort | default
//     frame_rate_hz: 25
//     max_age: 30
//     vehicle: {max_age: 15}
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/types.h"
#include "track/kalman_box_filter.h"

namespace YAML {
class Node;
}

namespace p2cws::track {

enum class TrackerAlgorithm {
  kSort,     // SORT as published (sort.py): one association pass, a track is reported only while
             // its streak of consecutive matches is >= min_hits
  kDefault,  // SORT's filter + two-pass association, lost-track re-association, sticky states
};
const char* TrackerAlgorithmName(TrackerAlgorithm a);  // "sort" | "default"

// Defaults are the default tracker's; SortTrackerConfig() gives SORT's published setting.
// Counts are in updates (calls to Update(), i.e. detector frames), IoU and scores in [0, 1].
struct TrackerConfig {
  TrackerAlgorithm algorithm = TrackerAlgorithm::kDefault;
  // The rate the filter's noise is tuned for: the time between updates is measured in frames
  // of this rate (SORT's noise values assume one frame at the sequence's own rate).
  double frame_rate_hz = 30.0;
  // Minimum IoU between a detection and a track's predicted box for a match (SORT: 0.3).
  // Default tracker: the first pass, high-score detections against confirmed and lost tracks.
  float iou_threshold = 0.3f;
  // A track that got no detection for more than this many updates is removed (SORT: 1).
  // Default tracker: a confirmed track stays `lost` this long and can be re-associated with
  // its id; 30 updates = 1 s at 30 Hz, long enough for a pedestrian passing behind another.
  int max_age = 30;
  // Matches in consecutive updates after the creating detection before a track is confirmed
  // (SORT: 3, and it counts again from 0 after any miss). Default tracker: once confirmed a
  // track stays confirmed (or lost) until removed.
  int min_hits = 1;

  // ---- default tracker only (SORT ignores these) ----
  // Detections >= high_score take part in the first pass and may start tracks; those in
  // [low_score, high_score) only in the second pass, where they can continue a confirmed track
  // that the first pass left unmatched (a partly occluded person scores low but is still there);
  // below low_score they are dropped.
  float high_score = 0.6f;
  float low_score = 0.1f;
  // A detection needs this score (>= high_score) to start a track: fewer tracks from clutter.
  float new_track_score = 0.7f;
  // A detection needs this score (in [high_score, new_track_score]) to start a *tentative* track;
  // the track is confirmed min_hits matches after its first detection >= new_track_score — when
  // a track started by that detection would be. A person walking into view scores low at first:
  // the track (its id, its history for the scene stage) then starts with the first usable box
  // instead of the first confident one. < 0: new_track_score (the behaviour before this key).
  float tentative_start_score = -1.0f;
  float StartScore() const {
    return tentative_start_score < 0 ? new_track_score : tentative_start_score;
  }
  // Minimum IoU in the second (low-score) pass; stricter than the first because low-score boxes
  // are the ambiguous ones.
  float low_iou_threshold = 0.5f;
  // Minimum IoU for a high-score detection to continue a tentative (unconfirmed) track.
  float tentative_iou_threshold = 0.3f;
  // Tracks created in the very first update are confirmed at once: at start-up every object is
  // already in view, there is nothing to gain by hiding it for min_hits frames.
  bool confirm_first_update = true;

  KalmanBoxConfig kalman;  // SORT's noise values
};

// SORT's published configuration: algorithm sort, max_age 1, min_hits 3, iou_threshold 0.3.
TrackerConfig SortTrackerConfig();

// Reads a tracker config from a YAML map; missing keys keep their defaults (the defaults of the
// `algorithm` the map names). Unknown keys, wrong types and out-of-range values throw
// core::Error naming `path` + key and the YAML line. Keys are the field names above, plus
// `kalman: {init_var, init_rate_var, process_var, process_rate_var, process_area_rate_var,
// measurement_pos_var, measurement_shape_var}`; `algorithm` is "sort" or "default".
TrackerConfig LoadTrackerConfig(const YAML::Node& node, const std::string& path = "tracker");
// Throws core::Error when a value is out of range (what LoadTrackerConfig checks).
void ValidateTrackerConfig(const TrackerConfig& config, const std::string& path = "tracker");

struct TrackerStats {
  int64_t updates = 0;
  int64_t detections = 0;           // detections passed in
  int64_t invalid_detections = 0;   // skipped: non-finite/empty box or NaN score
  int64_t dropped_low_score = 0;    // default tracker: below low_score
  int64_t time_not_increasing = 0;  // updates whose t_us was not after the previous one
  int64_t tracks_created = 0;
  int64_t tracks_removed = 0;
  int64_t tracks_degenerate = 0;  // removed because the filter's box degenerated (SORT's NaN)
};

// Hands out track ids; one source can be shared by several trackers so that ids are unique
// across class groups. Ids start at 1 (MOTChallenge convention) and are never reused.
class TrackIdSource {
 public:
  int Next() { return next_++; }

 private:
  int next_ = 1;
};

class Tracker {
 public:
  virtual ~Tracker() = default;
  virtual std::vector<core::Track> Update(const std::vector<core::Detection>& detections,
                                          int64_t t_us) = 0;
  // The live tracks extrapolated to t_us (frames between detector runs); changes nothing.
  virtual std::vector<core::Track> Predict(int64_t t_us) const = 0;
  virtual const TrackerStats& stats() const = 0;
  virtual const TrackerConfig& config() const = 0;
};

// Validates `config` (throws core::Error) and builds the tracker. `ids` (optional, must outlive
// the tracker) is shared with other trackers; without it the tracker numbers its own from 1.
std::unique_ptr<Tracker> CreateTracker(const TrackerConfig& config, TrackIdSource* ids = nullptr);

// Whether a track belongs in the tracker's output proper (a MOTChallenge file, a display):
// confirmed and matched to a detection in the latest update. For SORT this is exactly sort.py's
// output rule.
inline bool IsReported(const core::Track& t) {
  return t.state == core::TrackState::kConfirmed && t.frames_since_update == 0;
}

// ---- Class groups: pedestrians and vehicles are tracked separately, as the paper's code does.

enum class ClassGroup { kPedestrian, kVehicle };
// person and cyclist -> kPedestrian (vulnerable road users, the warning's subjects);
// car, bus, truck -> kVehicle. Within a group a detection may continue a track of another class
// of the group (detectors flip between car and truck); the track's class is the score-weighted
// majority of its detections.
ClassGroup GroupOf(core::ObjectClass c);

struct MultiClassTrackerConfig {
  TrackerConfig pedestrian;
  TrackerConfig vehicle;
};

// Top-level keys apply to both groups; `pedestrian:` and `vehicle:` maps override them per group:
//   tracker: {algorithm: default, max_age: 30, vehicle: {max_age: 15}}
MultiClassTrackerConfig LoadMultiClassTrackerConfig(const YAML::Node& node,
                                                    const std::string& path = "tracker");

class MultiClassTracker {
 public:
  // Validates and builds both trackers; throws core::Error.
  static std::unique_ptr<MultiClassTracker> Create(const MultiClassTrackerConfig& config);
  explicit MultiClassTracker(const MultiClassTrackerConfig& config);
  // Splits `detections` by ClassGroup, updates both trackers (a group without detections still
  // ages its tracks) and returns both outputs, pedestrians first. Ids are unique across groups.
  std::vector<core::Track> Update(const std::vector<core::Detection>& detections, int64_t t_us);
  std::vector<core::Track> Predict(int64_t t_us) const;
  const Tracker& group(ClassGroup g) const;

 private:
  std::unique_ptr<TrackIdSource> ids_;  // heap: the trackers hold its address
  std::unique_ptr<Tracker> pedestrian_;
  std::unique_ptr<Tracker> vehicle_;
  std::vector<core::Detection> split_[2];
};

}  // namespace p2cws::track
