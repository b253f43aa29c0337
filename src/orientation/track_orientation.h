// Head / body orientation over a track: eqs. (3)-(4) per frame (orientation.h), then a
// circular exponential average over the track (time constant tau_s), optionally blended with
// the direction of the track's image motion when it moves (motion_weight; measured in
// docs/ORIENTATION.md).
#pragma once

#include <array>
#include <opencv2/core/types.hpp>
#include <optional>
#include <unordered_map>

#include "core/types.h"

namespace p2cws::orientation {

// The paper-convention angle (0 image-left, 90 away, 180 image-right, 270 towards the camera)
// of an image-plane motion (vx right, vy down): moving up the image is moving away.
std::optional<double> MotionPaperAngleDeg(double vx_px, double vy_px);

struct OrientationTrackConfig {
  double tau_s = 0.2;          // circular EMA time constant (docs/ORIENTATION.md); 0 = no smoothing
  double motion_weight = 0.0;  // weight of the motion direction when moving, [0, 1]
  double min_motion_heights_per_s = 0.3;  // moving: box centre speed > 0.3 box heights / s
};

struct TrackOrientation {
  std::optional<double> body_deg, head_deg;  // smoothed (and fused) over the track
};

class OrientationTracker {
 public:
  explicit OrientationTracker(OrientationTrackConfig config = {}) : config_(config) {}
  // One observation of a track (angles from this frame's pose, nullopt when none).
  TrackOrientation Update(int track_id, int64_t t_us, std::optional<double> body_deg,
                          std::optional<double> head_deg, double vx_px, double vy_px,
                          double box_h_px);
  void Forget(int track_id) { tracks_.erase(track_id); }

 private:
  struct Circular {
    cv::Point2d u;  // unit vector of the angle, (cos, sin)
    bool valid = false;
  };
  struct State {
    Circular body, head;
    int64_t t_us = 0;
  };
  OrientationTrackConfig config_;
  std::unordered_map<int, State> tracks_;
};

}  // namespace p2cws::orientation
