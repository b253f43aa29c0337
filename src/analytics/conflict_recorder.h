// ConflictRecorder — the conflict record made from the pipeline's results, frame by frame
// (docs/ANALYTICS.md, "How the columns are made"): one ConflictRecord per conflict id of the
// warning engine, from its first event to its cancel, with a sample every 100 ms while it is
// issued; and the pedestrian / vehicle / crossing counts per 15 minutes. No I/O.
//
// Contract
//   Inputs : RecorderConfig (the unit's and camera's names, the crosswalks in site metres);
//            Add() with every frame's core::FrameResult in frame order.
//   Outputs: Add() / Finish() append the conflicts that ended and the count rows of the
//            intervals that closed. Finish() ends what is still open (a run's end).
//   Errors : none; non-finite values become "unknown" (nullopt), never a row.
//   Threads: one caller.
#pragma once

#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "analytics/conflict_record.h"
#include "core/geometry2d.h"
#include "core/types.h"

namespace p2cws::analytics {

struct RecorderCrosswalk {
  std::string id;
  core::Polygon2d polygon_m;
};

struct RecorderConfig {
  std::string rsu_id = "offline";
  std::string camera = "main";
  std::vector<RecorderCrosswalk> crosswalks;
  int64_t sample_period_ms = 100;
  size_t max_samples = 6000;         // per conflict (10 min at 100 ms); later ones are dropped
  size_t max_open_conflicts = 1024;  // a new one beyond this is not recorded (counted)
  double pet_radius_m = 2;           // observed PET: both within this of the conflict point
  double maneuver_speed_mps = 2;     // the vehicle's heading counts only at this speed
  double maneuver_turn_deg = 30;     // a heading change from this on is a turn
  int crosswalk_min_frames = 3;      // frames inside a crosswalk to count an object there
  double walking_speed_mps = 0.5;    // a crossing: on the crosswalk at this speed
};

struct RecorderOutput {
  std::vector<FinishedConflict> conflicts;
  std::vector<CountRow> counts;
};

struct RecorderStats {
  int64_t conflicts_started = 0, conflicts_finished = 0;
  int64_t conflicts_not_recorded = 0;  // over max_open_conflicts
  int64_t samples = 0, samples_dropped = 0;
  int64_t non_finite_values = 0;
};

class ConflictRecorder {
 public:
  explicit ConflictRecorder(RecorderConfig config);
  void Add(const core::FrameResult& r, RecorderOutput* out);
  // Ends every open conflict at `end_unix_ms` and writes the current (partial) interval.
  void Finish(int64_t end_unix_ms, RecorderOutput* out);
  const RecorderStats& Stats() const { return stats_; }
  size_t OpenConflicts() const { return open_.size(); }

 private:
  struct Open {
    FinishedConflict c;
    bool warned = false;  // the first warning-level event was seen
    std::optional<double> predicted_pet_s;
    int64_t last_sample_ms = -1;
    // The engine's maneuver (core::HasLaneManeuver) of the first event at the highest level
    // that had one; the heading rule decides without.
    std::optional<core::Maneuver> maneuver;
    core::Level maneuver_level = core::Level::kNone;
  };
  struct Bucket {
    int64_t start_ms = -1;
    std::set<int64_t> pedestrians, vehicles;
    // (crosswalk index, object id) -> frames inside, frames inside while walking
    std::map<std::pair<size_t, int64_t>, std::pair<int, int>> ped_inside, veh_inside;
  };
  void OnEvent(const core::WarningEvent& e, int64_t unix_ms, const core::FrameResult& r,
               RecorderOutput* out);
  void Sample(const core::FrameResult& r, int64_t unix_ms);
  void Count(const core::FrameResult& r, int64_t unix_ms, RecorderOutput* out);
  void CloseBucket(RecorderOutput* out);
  void Finalise(Open& o, int64_t end_unix_ms, RecorderOutput* out);
  std::optional<double> Finite(double v);

  RecorderConfig config_;
  std::map<uint64_t, Open> open_;
  Bucket bucket_;
  std::map<int64_t, std::deque<std::pair<int64_t, cv::Point2d>>> history_;  // pedestrian ground
  RecorderStats stats_;
};

}  // namespace p2cws::analytics
