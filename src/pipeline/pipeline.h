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
// Two cores (pipeline/detect_ahead.h): Process() is Detect() then Finish(). Detect() touches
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
// Config: pipeline_config.h (YAML sections of a run config or site file, docs/SITE.md).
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

#include "core/types.h"
#include "detect/detector.h"
#include "features/metric_features.h"
#include "features/pcnc_features.h"
#include "orientation/track_orientation.h"
#include "pipeline/pipeline_config.h"
#include "pose/pose_estimator.h"

namespace p2cws::intent {
class LiveIntent;
}
namespace p2cws::io {
class VehicleReportValidator;
}
namespace p2cws::warn {
class WarningEngine;
}

namespace p2cws::pipeline {

// The adaptive detect interval (ScheduleConfig::detect_every_n_frames_max): given the
// detector's time per call, the rest of a frame's time, the source's frame period (ms) and
// the interval now, the next interval in [k_min, k_max]. A frame costs detect / k + rest on one
// thread; with two (DetectAhead) max(detect / k, (detect / k + rest) / 2). Over 90 % of the
// period: the smallest k that fits (k_max if none); under: k - 1 if that fits in 70 %.
int NextDetectInterval(double detect_ms, double rest_ms, double period_ms, bool two_threads, int k,
                       int k_min, int k_max);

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
  int64_t tentative_rows = 0;         // pedestrian rows of unconfirmed tracks (near a road)
  int64_t static_track_frames = 0;    // person tracks x frames left out as static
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
    features::FeatureValues pose_values{};   // last valid pose columns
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
  // A tentative person track within scene.tentative_near_road_m of a road or crosswalk.
  bool TentativeNearRoad(const core::Track& t) const;
  // Static "persons" (track::StaticFilter), after the pose step: marks Track::is_static.
  void StaticStep(const core::Frame& frame, core::FrameResult* r);

  PipelineConfig config_;
  std::unique_ptr<detect::Detector> detector_;
  std::unique_ptr<pose::PoseEstimator> pose_;
  std::unique_ptr<pose::PoseEstimator> pose_helper_;
  std::unique_ptr<PoseWork> pose_work_;
  std::atomic<int> detect_interval_{1};  // read by Detect() (maybe another thread)
  double detect_ema_ms_ = -1, rest_ema_ms_ = -1;
  int64_t detect_samples_ = 0;  // detector calls seen by AdaptDetectInterval
  std::unique_ptr<TrackingImpl> tracking_;
  std::unique_ptr<features::PcncExtractor> pcnc_;
  std::unique_ptr<features::MetricExtractor> metric_;
  orientation::OrientationTracker orientation_;
  std::unique_ptr<intent::LiveIntent> intent_;
  std::unique_ptr<warn::WarningEngine> warn_;
  io::VehicleReportValidator* reports_ = nullptr;
  std::map<std::string, int64_t> obu_ids_;  // OBU station id -> engine id
  std::string feature_mode_;
  PipelineStats stats_;
  int64_t frame_counter_ = 0;                    // frames given to Process()
  std::map<int, int64_t> last_pose_t_us_;        // track id -> time of its last pose
  std::unordered_map<int, TrackMemory> memory_;  // per pedestrian track
  track::StaticFilter static_filter_;
  // This frame's pose outcome per track id: true = a confident pose (PoseStep -> StaticStep).
  std::unordered_map<int, bool> pose_outcome_;
};

}  // namespace p2cws::pipeline
