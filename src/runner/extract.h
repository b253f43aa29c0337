// `p2cws extract`: PCNC-format training rows for a site's own footage.
//
//   From track files (MOTChallenge `frame,id,left,top,width,height,...`, frame 1-based, boxes
//   1-based pixels, extra columns ignored): one row per pedestrian track per frame it appears
//   in; `ped_id` = the track id, `frame` = the MOT frame - 1 (PCNC counts from 0); the pose
//   columns are empty (no video); without a pose, `e_loc` samples the box's bottom corners.
//   Boxes are shifted to 0-based image pixels (x - 1, y - 1) before any feature, so that the
//   site's pixel coordinates line up with the image.
//   From a video: runs the pipeline (detect, track, pose, scene) and writes the same columns
//   with the pose filled in, plus an empty `crossing` column to label.
//
// Feature mode: `pcnc` (default; the reference's arithmetic, for PCNC-compatible rows) or
// `metric` (docs/FEATURES.md). Errors: core::Error naming the file (and line for tracks).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "pipeline/pipeline.h"

namespace p2cws::runner {

struct ExtractTracksOptions {
  std::string pedestrians;  // MOT file of pedestrian tracks
  std::string vehicles;     // optional MOT file of vehicle tracks (class: car)
  std::string site;         // site YAML
  double fps = 0;           // the video's frame rate (> 0)
  std::string out;          // CSV
  std::string mode = "pcnc";
  std::string video_id;  // `video` column; empty: the pedestrians file's stem
};

struct ExtractVideoOptions {
  std::string video;
  std::string site;
  std::string config;  // optional run config over the site file's sections
  std::string out;
  std::string mode;  // empty: the site's features.mode (pcnc by default)
  std::string video_id;
  int64_t max_frames = -1;
};

struct ExtractReport {
  int64_t rows = 0;
  int64_t pedestrian_tracks = 0;
  int64_t frames = 0;
  std::string skipped;  // MOT lines skipped, human summary ("" when none)
};

ExtractReport ExtractFromTracks(const ExtractTracksOptions& options);
// `progress(done, total)` after each frame (total -1 when unknown).
ExtractReport ExtractFromVideo(const ExtractVideoOptions& options,
                               const std::function<void(int64_t, int64_t)>& progress = {});

}  // namespace p2cws::runner
