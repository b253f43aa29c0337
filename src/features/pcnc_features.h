// The `pcnc` feature mode: the PCNC reference extractor's arithmetic, reproduced exactly (its
// quirks included) so that models trained on the released PCNC CSVs get at run time the inputs
// they were trained on. docs/FEATURES.md lists every quirk and what the paper meant instead
// (the `metric` mode, metric_features.h).
//
// Everything here is 2D and in image pixels. For each pedestrian track in a frame:
//   c = box centre (left + w/2, top + h/2), h = box height (pixels)
//   motion vs the track's previous row k-1:  d = c_k - c_{k-1},
//     speed = |d| * 2 * fps * H / ((h_k + h_{k-1}) * (f_k - f_{k-1}) * N)       (eq. 7/9 as coded)
//     the first row of a track: d = 0, speed = 0.   Pedestrians H 1.7, N 5; vehicles H 1.5, N 10.
//   n_group = #other pedestrians with |c_i - c_j| * 1.7 / h_i < 5                (raw count)
//   nearest vehicle by pixel distance d between centres (approaching or not):
//     v_dist = exp(-d * 1.5 / (10 * h_ped)), v_angle = 1 - cos(d_ped, d_veh) (NaN when either
//     motion vector is zero), v_speed = the vehicle's speed if >= 0.05 else 0; none: 0, 0, 0
//   crosswalk entrance (p1, p2) nearest to c by |c - (p1 + p2)| (a sum, not the midpoint):
//     e_dist = exp(-d * 1.7 / (10 * h)), e_angle = 1 - cos(d_ped, p1 - p2); none: 0, 0
//   e_loc = majority ADE20K label of the 3x3 neighbourhoods of the two heels, -1 when no sample
//     is inside the image.
// The constants are the site's Table I heights and Table II factors (site::Site), so the site
// file can change them; their defaults are the values above.
//
// Contract: Process() once per frame in frame order, with every pedestrian and vehicle track
// present in that frame. Per-track motion state lives inside (keyed by track id) until Forget().
// Not thread-safe; no allocation per call once the track maps have grown.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core/types.hpp>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/types.h"
#include "features/feature_values.h"
#include "site/site.h"

namespace p2cws::features {

// The centre and height the reference uses for a box.
cv::Point2d PcncCentre(const core::BoxTlwhPx& box);

// A track's previous row, for the motion step.
struct PcncMotionState {
  bool valid = false;
  cv::Point2d c;
  double h = 0;
  int64_t frame = 0;
};
struct PcncMotion {
  cv::Point2d d;     // pixels since the previous row (0 on the first row)
  double speed = 0;  // normalised: m/s / N
};
// One motion step (the first row when `prev` is invalid). `fps` is the video's frame rate,
// frames are the video's frame numbers (a gap of k frames divides by k).
PcncMotion PcncMotionStep(const PcncMotionState& prev, const cv::Point2d& c, double h,
                          int64_t frame, double fps, double mean_height_m, double norm);

// 1 - cos of the angle between a and b; NaN when either is the zero vector (the reference
// divides by a zero norm).
double PcncOneMinusCos(const cv::Point2d& a, const cv::Point2d& b);

// Majority label of the 3x3 neighbourhoods of the given points in the site's label map; ties go
// to the smallest class index; -1 when no sample is inside the image.
int PcncLocation(const site::Site& site, const std::vector<cv::Point2d>& points_px);

struct PcncPedestrian {
  int track_id = -1;
  core::BoxTlwhPx box;
  // The two heels in image pixels (from the pose); empty: the box's two bottom corners.
  std::vector<cv::Point2d> heels_px;
};
struct PcncVehicle {
  int track_id = -1;
  core::BoxTlwhPx box;
};
struct PcncFrame {
  int64_t frame = 0;  // video frame number
  double fps = 30;    // video frame rate
  std::vector<PcncPedestrian> pedestrians;
  std::vector<PcncVehicle> vehicles;
};

// The eight scalar features of one pedestrian (PCNC encoding) and its motion vector.
struct PcncScalars {
  double n_group = 0, p_speed = 0, v_dist = 0, v_angle = 0, v_speed = 0, e_dist = 0, e_angle = 0;
  int e_loc = -1;
  cv::Point2d motion_px;  // d_ped of this row
  int vehicle_id = -1;    // the nearest vehicle's track id, -1 when none
};

class PcncExtractor {
 public:
  explicit PcncExtractor(const site::Site& site);
  // out->at(i) belongs to frame.pedestrians[i].
  void Process(const PcncFrame& frame, std::vector<PcncScalars>* out);
  // Drops the motion state of a track (its id will not come back).
  void Forget(int track_id);
  size_t TrackedIds() const { return peds_.size() + vehicles_.size(); }

 private:
  const site::Site& site_;
  std::unordered_map<int, PcncMotionState> peds_, vehicles_;
  std::vector<PcncMotion> ped_motion_, veh_motion_;
};

// Writes the scalars into FeatureValues columns 42..49 (the pose columns are left alone).
void StorePcncScalars(const PcncScalars& s, features::FeatureValues* v);

}  // namespace p2cws::features
