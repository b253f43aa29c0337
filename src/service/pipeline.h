// Pipeline — the deterministic, single-threaded per-frame chain (docs/ARCHITECTURE.md):
//   Frame -> detect -> track -> pose -> scene (features, orientation) -> intent -> FrameResult
// Each stage is its own step with its own timing and failure counters. `Process()` gives the
// same output for the same frames and config, every time; tests and the offline `p2cws run`
// drive it directly. A stage that throws on one frame is counted in Stats() and the frame's
// result carries what the earlier stages produced: one bad frame never stops the run.
//
// Schedule: the detector runs on every n-th frame the pipeline is given (its own counter, not
// the source's frame numbers: a live source drops frames); between detector frames, and on a
// frame where the detector fails, the tracker predicts. Poses at most pose_rate_hz per track
// (pose_far_rate_hz for a pedestrian whose foot point is more than pose_near_crosswalk_m from
// every crosswalk), largest boxes first within max_poses_per_frame.
//
// Two cores (service/detect_ahead.h): Process() is Detect() then Finish(). Detect() touches
// only the detector, so a second thread may run it for the next frame while Finish() runs for
// this one; with EnablePoseHelper(), that thread then takes pose crops of the frame being
// finished (HelpPose) from the same work list as Finish(). The results are those of Process(),
// bit for bit, in any interleaving: each crop's result lands in its own slot and is merged in
// the fixed order.
//
// Scene and intention (with a site, `PipelineConfig::site`): for every pedestrian track that
// the tracker reports (confirmed, and updated at the last detector frame), the F_t values of
// Table II in the feature mode of the intention model (`pcnc` or `metric`, docs/FEATURES.md),
// the crossing-state estimate, ground-plane position, track-smoothed body/head orientation and
// P(crossing) per horizon (intent/live.h). Per-track state of every stage is keyed by track id
// and freed when the tracker removes the track (or it has not been seen for stale_track_s).
//
// Config (YAML, every key optional; sites/vtest.yaml and docs/SITE.md):
//   detector: {...}  pose: {...}  tracker: {...}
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
//
// Warnings (with a site that has a ground plane): every frame, the pedestrians' foot points in
// metres with their P(crossing), the vehicle tracks' foot points and the OBU vehicles
// (SetVehicleReports) go to the warning engine; its events are in FrameResult::warnings.
#pragma once

#include <array>
#include <atomic>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>

#include "analysis/metric_features.h"
#include "analysis/pcnc_features.h"
#include "analysis/track_features.h"
#include "core/types.h"
#include "detect/detector.h"
#include "pose/pose_estimator.h"
#include "site/site.h"
#include "warn/config.h"

namespace p2cws::intent {
class LiveIntent;
}
namespace p2cws::io {
class VehicleReportValidator;
}
namespace p2cws::warn {
class WarningEngine;
}

namespace p2cws::service {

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
  analysis::PoseMapping pose_mapping;
  analysis::MetricConfig metric;
  analysis::OrientationTrackConfig orientation;
  double stale_track_s = 5.0;  // per-track state of ids not seen for this long is freed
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
};

// The adaptive detect interval (ScheduleConfig::detect_every_n_frames_max): given the
// detector's time per call, the rest of a frame's time, the source's frame period (ms) and
// the interval now, the next interval in [k_min, k_max]. A frame costs detect / k + rest on one
// thread; with two (DetectAhead) max(detect / k, (detect / k + rest) / 2). Over 90 % of the
// period: the smallest k that fits (k_max if none); under: k - 1 if that fits in 70 %.
int NextDetectInterval(double detect_ms, double rest_ms, double period_ms, bool two_threads, int k,
                       int k_min, int k_max);

// Reads a run config or a site file (a site file holds these sections beside its own keys);
// errors name the file and key. Empty path: defaults. A file with `image_size_px` is a site
// file: its site is parsed too and set in `site`.
PipelineConfig LoadPipelineConfig(const std::string& path);
// The site file's sections first, then `config_path`'s (a later section replaces an earlier
// one); either may be empty.
PipelineConfig LoadRunConfig(const std::string& site_path, const std::string& config_path);

enum Stage {
  kStageDetect = 0,
  kStageTrack,
  kStagePose,
  kStageScene,
  kStageIntent,
  kStageWarn,
  kNumStages
};
const char* StageName(int s);

struct PipelineStats {
  int64_t frames = 0;
  std::array<double, kNumStages> total_ms{};  // summed wall time per stage
  std::array<int64_t, kNumStages> calls{};  // frames (detect, track, scene, intent) or crops (pose)
  std::array<int64_t, kNumStages> failures{};  // frames / crops on which the stage threw
  int64_t poses_skipped_budget = 0;
  int64_t poses_skipped_rate = 0;  // tracked pedestrians whose last pose is newer than the rate
  int64_t poses_far = 0;           // pose crops run for pedestrians away from every crosswalk
  int64_t poses_by_helper = 0;     // pose crops run by the helper thread (HelpPose)
  int64_t detector_frames_predicted =
      0;                              // frames where the tracker predicted (schedule or failure)
  int64_t pedestrian_rows = 0;        // pedestrian feature rows computed
  int64_t pedestrians_pose_held = 0;  // rows whose pose columns were held from an earlier pose
  int64_t intent_estimates = 0;       // P(crossing) values produced (pedestrian x frame)
  int64_t tracks_freed = 0;           // per-track states released
  int64_t warn_ticks = 0;             // frames the warning engine decided on
  int64_t obu_vehicles = 0;           // OBU vehicle observations given to the engine
  int64_t obu_fused = 0;              // ... of which replaced a camera vehicle track
  int detect_interval = 1;            // the detector's interval now (adaptive when live)
  int detect_interval_max_seen = 1;
};

class Pipeline {
 public:
  static std::unique_ptr<Pipeline> Create(const PipelineConfig& config);
  // The same with a detector of the caller's (config.detector is then unused): another model
  // family, or a scripted detector in tests.
  static std::unique_ptr<Pipeline> Create(const PipelineConfig& config,
                                          std::unique_ptr<detect::Detector> detector);
  ~Pipeline();

  core::FrameResult Process(const core::Frame& frame);

  // Process() in two parts, for running detection on another thread (service/detect_ahead.h).
  // `sequence` is the frame's number among the non-empty frames given to the pipeline (0, 1,
  // ...; Process() uses its own counter): it decides whether the detector is due. Detect() uses
  // only the detector and may run concurrently with Finish() of an earlier frame; never two
  // Detect() at once. Finish() takes the frames' outcomes in sequence order.
  struct DetectOutcome {
    bool ran = false;  // the schedule asked for the detector
    bool ok = false;   // it returned (false: it threw; `error` says why)
    std::vector<core::Detection> detections;
    std::string error;
    double ms = 0;
  };
  DetectOutcome Detect(const core::Frame& frame, int64_t sequence);
  core::FrameResult Finish(const core::Frame& frame, DetectOutcome detected);
  // A second pose estimator for HelpPose() (same config). Call before the first frame.
  void EnablePoseHelper();
  // From the helper thread: waits until Finish() of the frame with this `sequence` opens its
  // pose crops (or has passed them), then runs crops from the shared list until none is left.
  // Returns at once if the pose stage is off or Stop() was called.
  void HelpPose(int64_t sequence);
  void StopHelpers();
  // The sequence number the next non-empty frame will get.
  int64_t NextSequence() const { return frame_counter_; }
  const PipelineStats& Stats() const { return stats_; }
  const PipelineConfig& Config() const { return config_; }
  // The feature mode in use ("" without a site) and the intention horizons (empty without).
  const std::string& FeatureMode() const { return feature_mode_; }
  bool IntentActive() const { return intent_ != nullptr; }
  bool WarningsActive() const { return warn_ != nullptr; }
  // OBU vehicle reports for the warning stage (thread-safe; fed by a file replay or MQTT). The
  // pipeline reads the vehicles alive at each frame's time (seconds = t_us / 1e6, the site's
  // time base). Not owned; must outlive the pipeline.
  void SetVehicleReports(io::VehicleReportValidator* reports) { reports_ = reports; }

 private:
  Pipeline() = default;
  struct TrackingImpl;
  struct TrackMemory {
    int64_t last_seen_us = 0;
    bool has_pose = false;
    core::FeatureValues pose_values{};       // last valid pose columns
    std::array<cv::Point2d, 2> heels_rel{};  // heels relative to the box (x / w, y / h)
  };
  struct PoseJob {
    core::BoxTlwhPx box;
    int track_id = -1;
    int detection_index = -1;
    bool far = false;
    // Filled by whichever thread ran it:
    std::optional<core::Pose3D> pose;
    std::string error;  // non-empty: the estimator threw
    double ms = 0;
    bool by_helper = false;
  };
  struct PoseWork;  // the crops of the frame being finished, shared with HelpPose()
  void TrackStep(const core::Frame& frame, bool detected, core::FrameResult* r);
  void PoseStep(const core::Frame& frame, bool tracked, core::FrameResult* r);
  // Runs jobs from the open list with `estimator` until none is left.
  void RunPoseJobs(pose::PoseEstimator* estimator, bool helper);
  bool NearCrosswalk(const core::BoxTlwhPx& box) const;
  // After each frame (live, adaptive schedule): detect_ms < 0 when the detector did not run.
  void AdaptDetectInterval(double detect_ms, double rest_ms);
  void SceneStep(const core::Frame& frame, core::FrameResult* r);
  void IntentStep(core::FrameResult* r);
  void WarnStep(core::FrameResult* r);
  void RetireTracks(const core::FrameResult& r);
  void Forget(int track_id);
  bool SceneTrack(const core::Track& t) const;

  PipelineConfig config_;
  std::unique_ptr<detect::Detector> detector_;
  std::unique_ptr<pose::PoseEstimator> pose_;
  std::unique_ptr<pose::PoseEstimator> pose_helper_;
  std::unique_ptr<PoseWork> pose_work_;
  std::atomic<int> detect_interval_{1};  // read by Detect() (maybe another thread)
  double detect_ema_ms_ = -1, rest_ema_ms_ = -1;
  int64_t detect_samples_ = 0;  // detector calls seen by AdaptDetectInterval
  std::unique_ptr<TrackingImpl> tracking_;
  std::unique_ptr<analysis::PcncExtractor> pcnc_;
  std::unique_ptr<analysis::MetricExtractor> metric_;
  analysis::OrientationTracker orientation_;
  std::unique_ptr<intent::LiveIntent> intent_;
  std::unique_ptr<warn::WarningEngine> warn_;
  io::VehicleReportValidator* reports_ = nullptr;
  std::map<std::string, int64_t> obu_ids_;  // OBU station id -> engine id
  std::string feature_mode_;
  PipelineStats stats_;
  int64_t frame_counter_ = 0;                    // frames given to Process()
  std::map<int, int64_t> last_pose_t_us_;        // track id -> time of its last pose
  std::unordered_map<int, TrackMemory> memory_;  // per pedestrian track
};

}  // namespace p2cws::service
