// Per-frame vs per-track orientation on labelled video frames (docs/ORIENTATION.md: orientation per
// pedestrian track). Runs the pipeline with a site over the labelled video up to the last
// labelled frame, matches every labelled person (frame, box) to the pedestrian track whose box
// overlaps it most (IoU >= min_iou), and scores three estimates against the label:
//   frame   eqs. (3)-(4) on that frame's pose alone (what `p2cws eval orientation` scores),
//   track   the circular exponential average over the track up to that frame, for each
//           orientation::OrientationTrackConfig given (time constant, weight of the motion
//           direction),
//   motion  the direction of the track's image motion alone.
// Same metrics as Table IV (eval/orientation_eval.h): Acc 22.5, Acc 45, MAE, misses.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/orientation_eval.h"
#include "orientation/track_orientation.h"

namespace p2cws::eval {

struct TrackOrientationEvalOptions {
  std::string list_csv;  // labelled people, `video#frame,x,y,w,h,orientation_deg` (one video)
  std::string site;      // site file of that video
  std::string pose_variant = "full";
  double min_iou = 0.5;
  std::vector<std::pair<std::string, orientation::OrientationTrackConfig>>
      variants;  // empty: defaults
};

struct TrackOrientationEvalRow {
  std::string name;
  eval::OrientationScore score;
};

struct TrackOrientationEval {
  int people = 0, matched = 0;
  std::vector<TrackOrientationEvalRow> rows;
  nlohmann::json ToJson() const;
};

// `progress(done, total)` per frame. Throws core::Error for a bad list or site.
TrackOrientationEval EvaluateTrackOrientation(
    const TrackOrientationEvalOptions& options,
    const std::function<void(int64_t, int64_t)>& progress = {});

}  // namespace p2cws::eval
