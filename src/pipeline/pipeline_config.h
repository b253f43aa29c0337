// The pipeline's configuration: one struct per stage and the YAML loader of the run config /
// site file sections (docs/SITE.md lists every key). Errors name the file and key.
//
//   detector: {...}  pose: {...}  tracker: {...}  tracking: true
//   schedule:  {detect_every_n_frames: 1, detect_every_n_frames_max: 0 (live: adaptive),
//               pose: true, pose_min_box_height_px: 24,
//               max_poses_per_frame: 32, pose_rate_hz: 15, pose_far_rate_hz: (= pose_rate_hz),
//               pose_near_crosswalk_m: 5}
//   features:  {mode: pcnc|metric, pose_scale: 1.0, pose_offset_m: [x, y, z],
//               min_speed_dt_s: 0.5, orientation_tau_s: 0.2, orientation_motion_weight: 0}
//   intent:    {enabled: true, model: FILE, threads: 1, smoothing_tau_s: 0.3,
//               on_threshold: 0.6, off_threshold: 0.4}
//   warnings:  {...}  warn::EngineConfig (docs/WARNINGS.md), plus the stage's own keys
//               enabled, pedestrian_sigma_m, vehicle_sigma_m, obu_sigma_m, fuse_radius_m
#pragma once

#include <memory>
#include <string>

#include "detect/detector.h"
#include "features/metric_features.h"
#include "features/pose_features.h"
#include "io/privacy.h"
#include "orientation/track_orientation.h"
#include "pose/pose_estimator.h"
#include "site/site.h"
#include "track/static_filter.h"
#include "warn/config.h"
#include "warn/signals.h"

namespace p2cws::pipeline {

struct ScheduleConfig {
  int detect_every_n_frames = 1;
  // Live sources only (PipelineConfig::live): when a frame's estimated compute time exceeds 90 %
  // of the source's frame period, the detector interval grows up to this (the tracker predicts
  // in between), and shrinks back one step when the smaller interval fits in 70 %.
  // 0 (default): the interval stays detect_every_n_frames.
  int detect_every_n_frames_max = 0;
  bool pose = true;
  float pose_min_box_height_px = 24;
  int max_poses_per_frame = 32;
  // Per tracked pedestrian, at most this many poses per second (the paper samples features at
  // 15 Hz); 0 = every frame. Untracked detections get a pose on every frame.
  double pose_rate_hz = 15;
  // Pedestrians farther than pose_near_crosswalk_m (ground plane, metres) from every crosswalk
  // are posed at most at this rate; < 0: the same as pose_rate_hz, 0: every frame. Needs a site
  // with a ground plane and crosswalks; without, everyone counts as near.
  double pose_far_rate_hz = -1;
  double pose_near_crosswalk_m = 5;
};

struct SceneConfig {
  std::string mode;  // "pcnc" | "metric"; empty: the intention model's mode (pcnc without one)
  features::PoseMapping pose_mapping;
  features::MetricConfig metric;
  orientation::OrientationTrackConfig orientation;
  double stale_track_s = 5.0;  // per-track state of ids not seen for this long is freed
  // A tentative (unconfirmed) person track whose foot point is inside or within this distance of
  // a road or crosswalk takes part in the scene and warning stages (marked `tentative`); < 0:
  // only confirmed tracks do (docs/WARNINGS.md, "Tentative pedestrians").
  double tentative_near_road_m = 2.0;
  // Static "persons" (bins, bollards): track::StaticFilter (docs/TRACKING.md, "Static objects").
  track::StaticFilterConfig static_objects;
  float static_confident_pose_score = 0.5f;  // a pose at or above this is a person's
};

struct IntentStageConfig {
  bool enabled = true;
  std::string model_path;  // empty: DefaultIntentModel()
  int threads = 1;
  double smoothing_tau_s = 0.3;
  double on_threshold = 0.6, off_threshold = 0.4;
};

// The warning stage: the collision-warning engine (src/warn) fed with the pedestrians' ground
// positions and P(crossing), the camera's vehicle tracks and the OBU vehicle reports.
struct WarnStageConfig {
  bool enabled = true;              // off without a ground plane (no metres)
  warn::EngineConfig engine;        // the site file's `warnings:` section
  double pedestrian_sigma_m = 0.3;  // camera foot-point noise, one sigma
  double vehicle_sigma_m = 0.5;     // camera vehicle foot point (the box's bottom centre)
  double obu_sigma_m = 0.5;         // GNSS position of an OBU report
  double fuse_radius_m = 3.0;       // an OBU vehicle and a camera vehicle track this close are one
  // Signal states (warn/signals.h): the `p2cws run --signals` replay in source time, or live the
  // received SPATEMs in UNIX time (read on the vehicle reports' clock); null: none.
  std::shared_ptr<const warn::SignalSource> signals;
};

// <model dir>/intent-best-nostate.p2int: the `best-nostate` preset that scripts/setup.sh
// trains from ../shared/data/pcnc.
std::string DefaultIntentModel();

struct PipelineConfig {
  PipelineConfig() { detector.score_threshold = 0.2f; }  // low-score pass of the tracker
  detect::DetectorConfig detector;
  pose::PoseConfig pose;
  ScheduleConfig schedule;
  bool tracking = true;      // link tracks when the tracking stage is available
  std::string tracker_yaml;  // the raw `tracker:` section, parsed by the tracking stage
  std::string config_path;   // for error messages
  // Frame rate of the source, frames/s; the tracker's frame_rate_hz defaults to it when the
  // `tracker:` section does not set one (0: leave the tracker's own default). The `pcnc`
  // feature mode needs it (its speeds are per video frame).
  double source_fps = 0;
  // The site (crosswalks, regions, homography); without one there is no scene/intent stage.
  std::shared_ptr<const site::Site> site;
  SceneConfig scene;
  IntentStageConfig intent;
  WarnStageConfig warn;
  // Inference threads for OpenCV DNN, set once by Create() (0: OpenCV's default).
  int threads = 0;
  // A live source (serve's live mode): the adaptive detect interval may act. Offline runs keep
  // a fixed schedule, so their results do not depend on the machine's speed.
  bool live = false;
  // The vehicle reports (Pipeline::SetVehicleReports) are timed in UNIX time — live OBU / CAM
  // reports, GNSS-timed —: the warning stage reads them at each frame's unix_us and moves their
  // times onto the source clock (by the frame's unix_us - t_us). false: they are on the source
  // clock (a recorded file replayed in video time).
  bool reports_unix_time = false;
  // `privacy: {faces: blur | off}`: what the image outputs (annotated video, clips, the live
  // view) do to faces (io/privacy.h). Not used by the stages; the runner hands it to the sinks.
  io::PrivacyConfig privacy;
};

// Reads a run config or a site file (a site file holds these sections beside its own keys);
// errors name the file and key. Empty path: defaults. A file with `image_size_px` is a site
// file: its site is parsed too and set in `site`.
PipelineConfig LoadPipelineConfig(const std::string& path);
// The site file's sections first, then `config_path`'s (a later section replaces an earlier
// one); either may be empty.
PipelineConfig LoadRunConfig(const std::string& site_path, const std::string& config_path);

}  // namespace p2cws::pipeline
