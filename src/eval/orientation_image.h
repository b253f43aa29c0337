// Body and head orientation of the pedestrians in one image, behind `p2cws orientation`
// (paper eqs. (3)-(4), the paper's angle convention; docs/ORIENTATION.md): the detector finds
// the people (or the caller gives one box), BlazePose estimates each one's 3D pose, and
// orientation::OrientationOf() turns it into body and head angles with their world-frame
// vectors; a saved calibration (`p2cws eval orientation --save-calibration`) adds the
// calibrated body angle.
//
// Contract: EstimateImageOrientation() logs a warning when there is no person or no pose,
// writes `out_image` when asked (boxes and top-view facing arrows) and returns every person,
// with or without a pose; printing is the caller's. Errors: core::Error for an unreadable image
// or video frame, a malformed or outside `box`, a bad config or calibration file, or an
// `out_image` that cannot be written; the messages name the file or the flag (e.g. "--box").
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/types.h"
#include "orientation/orientation.h"

namespace p2cws::eval {

// The options of `p2cws orientation`, one field per flag.
struct ImageOrientationOptions {
  std::string image;          // image file or `<video>#<frame>` (e.g. vtest.avi#120)
  std::string box;            // "x,y,w,h" pixels: only this person (no detector); empty: detect
  std::string config;         // run config YAML (detector:, pose: sections); empty: defaults
  std::string variant;        // BlazePose variant; empty: the config's
  std::string calibration;    // calibration JSON; empty: none
  std::string camera;         // camera of a per-camera calibration; empty: the video's file name
  std::string out_image;      // image with boxes and facing arrows to write; empty: none
  float score = -1;           // detector score threshold; < 0: the config's
  float min_pose_score = -1;  // pose flag threshold; < 0: the config's
};

struct ImagePerson {
  core::BoxTlwhPx box;
  float detection_score = -1;  // -1: box given by the user
  std::optional<core::Pose3D> pose;
  std::optional<orientation::OrientationLine> body, head;
  std::optional<double> body_deg, head_deg, body_calibrated_deg;
};

struct ImageOrientation {
  std::string image;  // as given
  int width = 0, height = 0;
  std::string pose_variant;
  float min_pose_score = 0;
  std::string calibration;  // the calibration file applied; empty: none
  std::vector<ImagePerson> people;
  int with_orientation = 0;  // people with a body angle

  // What `--json` prints: image, width, height, convention, pose_variant, people (box,
  // detection_score, pose_score, body, head), calibration, message (no person).
  nlohmann::json ToJson() const;
};

ImageOrientation EstimateImageOrientation(const ImageOrientationOptions& options);

}  // namespace p2cws::eval
