#include "pipeline/pipeline.h"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <set>

#include "core/error.h"
#include "core/geometry2d.h"
#include "core/paths.h"
#include "features/feature_vector.h"
#include "orientation/orientation.h"
#include "track/tracker.h"
#ifdef P2CWS_HAVE_TORCH
#include "intent/live.h"
#else
namespace p2cws::intent {
// Built without the intent stage (no LibTorch, e.g. the sanitizer build): Pipeline keeps its
// unique_ptr member, which stays null, and its destructor needs a complete type to compile.
class LiveIntent {};
}  // namespace p2cws::intent
#endif
#include "io/vehicle_report.h"
#include "pipeline/fusion.h"
#include "warn/engine.h"

namespace p2cws::pipeline {

namespace {
double NowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

const char* StageName(int s) {
  static const char* names[kNumStages] = {"detect", "track", "pose", "scene", "intent", "warn"};
  return s >= 0 && s < kNumStages ? names[s] : "?";
}

// The tracker's own defaults suit detectors whose scores spread over 0..1 (the MOT15 Faster
// R-CNN detections it was tuned on). CenterNet's person scores are lower — clearly visible
// walkers score 0.55-0.65 (docs/MODELS.md) — so without a `tracker:` section the pipeline
// shifts the score gates down to match; a `tracker:` section replaces this whole default.
// Tentative tracks start at high_score (people walking into view score 0.35-0.4 for 1-3
// frames first; docs/WARNINGS.md, "Tentative pedestrians") and are confirmed at 0.4.
constexpr const char* kDefaultTrackerYaml =
    "{high_score: 0.35, new_track_score: 0.4, tentative_start_score: 0.35, low_score: 0.2}";

struct Pipeline::TrackingImpl {
  std::unique_ptr<track::MultiClassTracker> tracker;
};

Pipeline::~Pipeline() = default;

std::unique_ptr<Pipeline> Pipeline::Create(const PipelineConfig& config) {
  return Create(config, nullptr);
}

std::unique_ptr<Pipeline> Pipeline::Create(const PipelineConfig& config,
                                           std::unique_ptr<detect::Detector> detector) {
  std::unique_ptr<Pipeline> p(new Pipeline());
  p->config_ = config;
  p->pose_work_ = std::make_unique<PoseWork>();
  p->static_filter_ = track::StaticFilter(config.scene.static_objects);
  p->detect_interval_ = config.schedule.detect_every_n_frames;
  p->stats_.detect_interval = p->stats_.detect_interval_max_seen =
      config.schedule.detect_every_n_frames;
  // Threads are the service's: set once here, never inside a stage. OpenCV's pool (the opencv
  // backend, image operations) and each XNNPACK model's own pool get the same count.
  detect::DetectorConfig dc = config.detector;
  pose::PoseConfig pc = config.pose;
  if (config.threads > 0) {
    cv::setNumThreads(config.threads);
    dc.num_threads = pc.num_threads = config.threads;
  }
  p->detector_ = detector ? std::move(detector) : detect::Detector::Create(dc);
  if (config.schedule.pose) p->pose_ = pose::PoseEstimator::Create(pc);
  if (config.tracking) {
    const std::string where =
        (config.config_path.empty() ? "config" : config.config_path) + ": tracker";
    YAML::Node node =
        YAML::Load(config.tracker_yaml.empty() ? kDefaultTrackerYaml : config.tracker_yaml);
    track::MultiClassTrackerConfig tc = track::LoadMultiClassTrackerConfig(node, where);
    const bool rate_set = node.IsMap() && node["frame_rate_hz"];
    if (!rate_set && config.source_fps > 0) {
      tc.pedestrian.frame_rate_hz = tc.vehicle.frame_rate_hz = config.source_fps;
    }
    p->tracking_ = std::make_unique<TrackingImpl>();
    p->tracking_->tracker = track::MultiClassTracker::Create(tc);
  }
  if (config.site) {
    if (!config.tracking)
      throw core::Error(
          "the scene stage (a site) needs tracking: remove `tracking: false` / --no-track");
    std::string mode = config.scene.mode;
#ifdef P2CWS_HAVE_TORCH
    if (config.intent.enabled) {
      const std::string model =
          config.intent.model_path.empty() ? DefaultIntentModel() : config.intent.model_path;
      if (!core::FileExists(model)) {
        if (!config.intent.model_path.empty())
          throw core::Error("intent.model '" + model + "': no such file");
        spdlog::warn(
            "intention stage off: no default model {} (scripts/setup.sh trains it from "
            "../shared/data/pcnc when that data is present)",
            model);
      } else {
        intent::LiveIntentConfig lc;
        lc.model_path = model;
        lc.feature_mode = mode;
        lc.threads = config.intent.threads;
        lc.smoothing_tau_s = config.intent.smoothing_tau_s;
        lc.on_threshold = config.intent.on_threshold;
        lc.off_threshold = config.intent.off_threshold;
        p->intent_ = intent::LiveIntent::Create(lc);
        mode = p->intent_->info().features.mode;
      }
    }
#else
    if (config.intent.enabled) spdlog::warn("intention stage off: this build has no LibTorch");
#endif
    p->feature_mode_ = mode.empty() ? "pcnc" : mode;
    if (p->feature_mode_ == "pcnc") {
      if (!(config.source_fps > 0))
        throw core::Error(
            "the pcnc feature mode needs the source's frame rate (speeds are per frame)");
      p->pcnc_ = std::make_unique<features::PcncExtractor>(*config.site);
    } else {
      p->metric_ = std::make_unique<features::MetricExtractor>(*config.site, config.scene.metric);
    }
    p->orientation_ = orientation::OrientationTracker(config.scene.orientation);
    if (config.warn.enabled) {
      if (!config.site->ground) {
        spdlog::warn(
            "warning stage off: the site {} has no ground_plane (the engine works in "
            "metres)",
            config.site->path);
      } else {
        warn::SiteGeometry g;
        for (const auto& c : config.site->crosswalks)
          if (c.polygon_m.size() >= 3) g.crosswalks.push_back({c.id, c.polygon_m, c.signal_group});
        for (const auto& r : config.site->roads)
          if (r.polygon_m.size() >= 3) g.roads.push_back({r.id, r.polygon_m});
        for (const auto& l : config.site->lanes)
          if (l.centerline_m.size() >= 2)
            g.lanes.push_back(
                {l.id, l.centerline_m, l.width_m, l.next, l.signal_group, l.stop_line_m});
        warn::ValidateSiteGeometry(g, config.site->path);
        p->warn_ = std::make_unique<warn::WarningEngine>(g, config.warn.engine);
      }
    }
  }
  return p;
}

Pipeline::DetectOutcome Pipeline::Detect(const core::Frame& frame, int64_t sequence) {
  DetectOutcome d;
  if (frame.image_bgr.empty()) return d;
  // The pipeline's own counter: a live source's frame numbers skip when frames are dropped.
  if (sequence % detect_interval_.load(std::memory_order_relaxed) != 0) return d;
  d.ran = true;
  const double t0 = NowMs();
  try {
    d.detections = detector_->Detect(frame.image_bgr);
    d.ok = true;
  } catch (const std::exception& e) {
    d.error = e.what();
  }
  d.ms = NowMs() - t0;
  return d;
}

void Pipeline::TrackStep(const core::Frame& frame, bool detected, core::FrameResult* r) {
  if (!tracking_) return;
  const double t0 = NowMs();
  try {
    // No detector output (schedule or failure): predict; an update with no detections would
    // age every track as if everyone had left.
    if (detected) {
      r->tracks = tracking_->tracker->Update(r->detections, frame.t_us);
    } else {
      r->tracks = tracking_->tracker->Predict(frame.t_us);
      ++stats_.detector_frames_predicted;
    }
  } catch (const std::exception& e) {
    ++stats_.failures[kStageTrack];
    spdlog::warn("frame {}: tracker failed: {}", frame.index, e.what());
  }
  stats_.total_ms[kStageTrack] += NowMs() - t0;
  ++stats_.calls[kStageTrack];
}

bool Pipeline::SceneTrack(const core::Track& t) const {
  if (t.is_static) return false;
  return track::IsReported(t) || TentativeNearRoad(t);
}

bool Pipeline::TentativeNearRoad(const core::Track& t) const {
  const double near_m = config_.scene.tentative_near_road_m;
  if (t.state != core::TrackState::kTentative || t.frames_since_update != 0 ||
      t.cls != core::ObjectClass::kPerson || near_m < 0 || !config_.site)
    return false;
  const site::Site& s = *config_.site;
  const cv::Point2d foot_px = features::FootPointPx(t.box);
  if (s.InRoadPx(foot_px)) return true;
  if (!s.ground) return false;  // no metres: inside only
  const cv::Point2d foot = s.ground->ToM(foot_px);
  for (const auto& c : s.crosswalks)
    if (c.polygon_m.size() >= 3 && core::DistancePointPolygon(foot, c.polygon_m) <= near_m)
      return true;
  for (const auto& rd : s.roads)
    if (rd.polygon_m.size() >= 3 && core::DistancePointPolygon(foot, rd.polygon_m) <= near_m)
      return true;
  return false;
}

void Pipeline::StaticStep(const core::Frame& frame, core::FrameResult* r) {
  if (!config_.scene.static_objects.enabled) return;
  for (auto& t : r->tracks) {
    if (t.cls != core::ObjectClass::kPerson) continue;
    if (t.state != core::TrackState::kRemoved && t.frames_since_update == 0) {
      const auto it = pose_outcome_.find(t.id);
      static_filter_.Update(t.id, frame.t_us, t.box, it != pose_outcome_.end(),
                            it != pose_outcome_.end() && it->second);
    }
    t.is_static = static_filter_.IsStatic(t.id);
    stats_.static_track_frames += t.is_static;
  }
  pose_outcome_.clear();
}

// The crops of the frame being finished: Finish() opens the list, it and the helper thread
// (HelpPose) take jobs from it under `mu`, Finish() closes it when every job has returned.
struct Pipeline::PoseWork {
  std::mutex mu;
  std::condition_variable cv;
  int64_t open_sequence = -1;    // the frame whose crops are open, -1: none
  int64_t passed_sequence = -1;  // the newest frame whose pose phase has ended
  const cv::Mat* image = nullptr;
  std::vector<PoseJob>* jobs = nullptr;
  size_t next = 0;     // the next job to take
  size_t running = 0;  // jobs taken and not yet returned
  bool stop = false;
};

void Pipeline::EnablePoseHelper() {
  // The same model, backend and threads as the caller's estimator.
  if (pose_ && !pose_helper_) pose_helper_ = pose::PoseEstimator::Create(pose_->Config());
}

void Pipeline::StopHelpers() {
  std::lock_guard<std::mutex> lock(pose_work_->mu);
  pose_work_->stop = true;
  pose_work_->cv.notify_all();
}

void Pipeline::HelpPose(int64_t sequence) {
  if (!pose_helper_) return;
  {
    std::unique_lock<std::mutex> lock(pose_work_->mu);
    pose_work_->cv.wait(lock, [&] {
      return pose_work_->stop || pose_work_->open_sequence == sequence ||
             pose_work_->passed_sequence >= sequence;
    });
    if (pose_work_->stop || pose_work_->open_sequence != sequence) return;
  }
  RunPoseJobs(pose_helper_.get(), true);
}

void Pipeline::RunPoseJobs(pose::PoseEstimator* estimator, bool helper) {
  PoseWork& w = *pose_work_;
  std::unique_lock<std::mutex> lock(w.mu);
  while (w.jobs != nullptr && w.next < w.jobs->size()) {
    PoseJob& job = (*w.jobs)[w.next++];
    const cv::Mat& image = *w.image;
    ++w.running;
    lock.unlock();
    const double t0 = NowMs();
    try {
      job.pose = estimator->Estimate(image, job.box);
    } catch (const std::exception& e) {
      job.error = e.what();
      if (job.error.empty()) job.error = "unknown error";
    }
    job.ms = NowMs() - t0;
    job.by_helper = helper;
    lock.lock();
    --w.running;
    w.cv.notify_all();
  }
}

bool Pipeline::NearCrosswalk(const core::BoxTlwhPx& box) const {
  if (!config_.site || !config_.site->ground) return true;
  const cv::Point2d foot = config_.site->ground->ToM(features::FootPointPx(box));
  bool any = false;
  for (const auto& c : config_.site->crosswalks) {
    if (c.polygon_m.size() < 3) continue;
    any = true;
    if (core::DistancePointPolygon(foot, c.polygon_m) <= config_.schedule.pose_near_crosswalk_m)
      return true;
  }
  return !any;
}

void Pipeline::PoseStep(const core::Frame& frame, bool tracked, core::FrameResult* r) {
  const int64_t sequence = frame_counter_;
  std::vector<PoseJob> jobs;
  auto wanted = [&](core::ObjectClass c, const core::BoxTlwhPx& b) {
    return c == core::ObjectClass::kPerson && b.h >= config_.schedule.pose_min_box_height_px;
  };
  if (pose_ && tracked) {
    // Rate limit per track; half a frame of slack so 15 Hz on a 30 fps source is every
    // second frame, not every third.
    const ScheduleConfig& sc = config_.schedule;
    const double far_hz = sc.pose_far_rate_hz < 0 ? sc.pose_rate_hz : sc.pose_far_rate_hz;
    const double slack_us = config_.source_fps > 0 ? 0.5e6 / config_.source_fps : 0;
    for (const auto& t : r->tracks) {
      if (!SceneTrack(t) || !wanted(t.cls, t.box)) continue;
      const bool far = far_hz != sc.pose_rate_hz && !NearCrosswalk(t.box);
      const double hz = far ? far_hz : sc.pose_rate_hz;
      const double period_us = hz > 0 ? 1e6 / hz : 0;
      const auto last = last_pose_t_us_.find(t.id);
      if (period_us > 0 && last != last_pose_t_us_.end() &&
          frame.t_us - last->second + slack_us < period_us) {
        ++stats_.poses_skipped_rate;
        continue;
      }
      PoseJob job;
      job.box = t.box;
      job.track_id = t.id;
      job.far = far;
      jobs.push_back(std::move(job));
    }
  } else if (pose_) {
    for (size_t i = 0; i < r->detections.size(); ++i) {
      const auto& d = r->detections[i];
      if (wanted(d.cls, d.box)) {
        PoseJob job;
        job.box = d.box;
        job.detection_index = static_cast<int>(i);
        jobs.push_back(std::move(job));
      }
    }
  }
  // Largest (nearest) first within the budget.
  std::stable_sort(jobs.begin(), jobs.end(),
                   [](const PoseJob& a, const PoseJob& b) { return a.box.h > b.box.h; });
  const auto budget = static_cast<size_t>(config_.schedule.max_poses_per_frame);
  if (jobs.size() > budget) {
    stats_.poses_skipped_budget += static_cast<int64_t>(jobs.size() - budget);
    jobs.resize(budget);
  }
  PoseWork& w = *pose_work_;
  {
    std::lock_guard<std::mutex> lock(w.mu);
    w.image = &frame.image_bgr;
    w.jobs = &jobs;
    w.next = 0;
    w.open_sequence = sequence;
    w.cv.notify_all();
  }
  if (pose_) RunPoseJobs(pose_.get(), false);
  {
    std::unique_lock<std::mutex> lock(w.mu);
    w.cv.wait(lock, [&] { return w.running == 0; });
    w.jobs = nullptr;
    w.image = nullptr;
    w.open_sequence = -1;
    w.passed_sequence = sequence;
    w.cv.notify_all();
  }
  pose_outcome_.clear();
  for (PoseJob& job : jobs) {
    if (job.track_id >= 0 && job.error.empty()) last_pose_t_us_[job.track_id] = frame.t_us;
    if (job.track_id >= 0 && job.error.empty())
      pose_outcome_[job.track_id] =
          job.pose && job.pose->pose_score >= config_.scene.static_confident_pose_score;
    if (!job.error.empty()) {
      ++stats_.failures[kStagePose];
      spdlog::warn("frame {}: pose failed: {}", frame.index, job.error);
    } else if (job.pose) {
      job.pose->track_id = job.track_id;
      job.pose->detection_index = job.detection_index;
      r->poses.push_back(std::move(*job.pose));
    }
    stats_.poses_far += job.far;
    stats_.poses_by_helper += job.by_helper;
    stats_.total_ms[kStagePose] += job.ms;
    ++stats_.calls[kStagePose];
  }
}

void Pipeline::SceneStep(const core::Frame& frame, core::FrameResult* r) {
  if (!pcnc_ && !metric_) return;
  const double t0 = NowMs();
  try {
    std::unordered_map<int, int> pose_of;  // track id -> index into r->poses
    for (size_t i = 0; i < r->poses.size(); ++i)
      if (r->poses[i].track_id >= 0) pose_of[r->poses[i].track_id] = static_cast<int>(i);
    std::vector<const core::Track*> peds, vehicles;
    for (const auto& t : r->tracks) {
      if (!SceneTrack(t)) continue;
      if (t.cls == core::ObjectClass::kPerson)
        peds.push_back(&t);
      else if (core::IsVehicle(t.cls))
        vehicles.push_back(&t);
    }
    r->pedestrians.resize(peds.size());
    for (size_t i = 0; i < peds.size(); ++i) {
      const core::Track& t = *peds[i];
      core::PedestrianResult& p = r->pedestrians[i];
      p.track_id = t.id;
      p.t_us = frame.t_us;
      p.box = t.box;
      p.tentative = t.state == core::TrackState::kTentative;
      stats_.tentative_rows += p.tentative;
      p.features = features::NanFeatureValues();
      TrackMemory& mem = memory_[t.id];
      mem.last_seen_us = frame.t_us;
      const auto it = pose_of.find(t.id);
      if (it != pose_of.end()) {
        const core::Pose3D& pose = r->poses[it->second];
        p.pose_index = it->second;
        features::PoseFeatureValues(pose, config_.scene.pose_mapping, &mem.pose_values);
        mem.has_pose = true;
        for (int k = 0; k < 2; ++k) {
          const auto& heel = pose.image[k == 0 ? core::kLeftHeel : core::kRightHeel];
          mem.heels_rel[k] = {(heel.u_px - t.box.x) / std::max(t.box.w, 1.0),
                              (heel.v_px - t.box.y) / std::max(t.box.h, 1.0)};
        }
      } else if (mem.has_pose) {
        p.pose_held = true;
        ++stats_.pedestrians_pose_held;
      }
      p.has_pose = mem.has_pose;
      if (mem.has_pose)
        std::copy(mem.pose_values.begin(),
                  mem.pose_values.begin() + features::kNumPoseFeatureValues, p.features.begin());
    }
    if (pcnc_) {
      features::PcncFrame f;
      f.frame = frame.index;
      f.fps = config_.source_fps;
      for (const core::Track* t : peds) {
        features::PcncPedestrian pp{t->id, t->box, {}};
        const TrackMemory& mem = memory_[t->id];
        if (mem.has_pose) {
          // The heels where the last pose put them in the box (the rate limit skips frames).
          for (const auto& h : mem.heels_rel)
            pp.heels_px.emplace_back(t->box.x + h.x * t->box.w, t->box.y + h.y * t->box.h);
        }
        f.pedestrians.push_back(std::move(pp));
      }
      for (const auto* v : vehicles) f.vehicles.push_back({v->id, v->box});
      std::vector<features::PcncScalars> out;
      pcnc_->Process(f, &out);
      for (size_t i = 0; i < peds.size(); ++i) {
        features::StorePcncScalars(out[i], &r->pedestrians[i].features);
        const cv::Point2d foot = features::FootPointPx(peds[i]->box);
        r->pedestrians[i].in_road = config_.site->InRoadPx(foot);
        if (config_.site->ground) r->pedestrians[i].ground_m = config_.site->ground->ToM(foot);
      }
    } else {
      features::MetricFrame f;
      f.frame = frame.index;
      f.t_us = frame.t_us;
      for (size_t i = 0; i < peds.size(); ++i) {
        const int pi = r->pedestrians[i].pose_index;
        f.pedestrians.push_back({peds[i]->id, peds[i]->box, pi >= 0 ? &r->poses[pi] : nullptr});
      }
      for (const auto* v : vehicles) f.vehicles.push_back({v->id, v->cls, v->box});
      std::vector<features::MetricResult> out;
      metric_->Process(f, &out);
      for (size_t i = 0; i < peds.size(); ++i) {
        core::PedestrianResult& p = r->pedestrians[i];
        const features::FeatureValues enc = features::EncodeFeatureValues(out[i].m);
        std::copy(enc.begin() + features::kNumPoseFeatureValues, enc.end(),
                  p.features.begin() + features::kNumPoseFeatureValues);
        p.in_road = out[i].in_road;
        p.ground_m = out[i].ground_m;
        if (out[i].ground_m) p.velocity_mps = out[i].velocity;
      }
    }
    // Orientation per track (eqs. 3-4 on this frame's pose, smoothed over the track).
    for (size_t i = 0; i < peds.size(); ++i) {
      core::PedestrianResult& p = r->pedestrians[i];
      if (p.pose_index >= 0) {
        const orientation::PoseOrientation po = orientation::OrientationOf(r->poses[p.pose_index]);
        p.body_deg_frame = po.body_deg;
        p.head_deg_frame = po.head_deg;
      }
      p.velocity_pxps = {peds[i]->vx_pxps, peds[i]->vy_pxps};
      const auto o = orientation_.Update(p.track_id, frame.t_us, p.body_deg_frame, p.head_deg_frame,
                                         peds[i]->vx_pxps, peds[i]->vy_pxps, peds[i]->box.h);
      p.body_deg = o.body_deg;
      p.head_deg = o.head_deg;
    }
    stats_.pedestrian_rows += static_cast<int64_t>(peds.size());
  } catch (const std::exception& e) {
    ++stats_.failures[kStageScene];
    r->pedestrians.clear();
    spdlog::warn("frame {}: scene stage failed: {}", frame.index, e.what());
  }
  stats_.total_ms[kStageScene] += NowMs() - t0;
  ++stats_.calls[kStageScene];
}

void Pipeline::IntentStep(core::FrameResult* r) {
#ifdef P2CWS_HAVE_TORCH
  if (!intent_) return;
  r->horizons_s = intent_->horizons_s();
  if (r->pedestrians.empty()) return;
  const double t0 = NowMs();
  try {
    std::vector<intent::LivePedestrian> in(r->pedestrians.size());
    for (size_t i = 0; i < in.size(); ++i) {
      in[i].track_id = r->pedestrians[i].track_id;
      in[i].values = r->pedestrians[i].features;
      in[i].crossing_state = r->pedestrians[i].in_road ? 1 : 0;
    }
    std::vector<intent::LiveEstimate> out;
    intent_->Process(r->t_us, in, &out);
    for (size_t i = 0; i < out.size(); ++i) {
      if (!out[i].ready) continue;
      r->pedestrians[i].p_cross = out[i].p_smoothed;
      r->pedestrians[i].p_cross_raw = out[i].p_raw;
      r->pedestrians[i].crossing = out[i].crossing;
      stats_.intent_estimates += static_cast<int64_t>(out[i].p_smoothed.size());
    }
  } catch (const std::exception& e) {
    ++stats_.failures[kStageIntent];
    spdlog::warn("frame {}: intent stage failed: {}", r->frame_index, e.what());
  }
  stats_.total_ms[kStageIntent] += NowMs() - t0;
  ++stats_.calls[kStageIntent];
#else
  (void)r;
#endif
}

void Pipeline::WarnStep(core::FrameResult* r) {
  if (!warn_) return;
  const double t0 = NowMs();
  try {
    const WarnStageConfig& wc = config_.warn;
    warn::TickInput tick;
    tick.t_us = r->t_us;
    // The reports' and signals' clock: the source's, or UNIX time (config_.reports_unix_time).
    const int64_t report_clock_us = config_.reports_unix_time ? r->unix_us - r->t_us : 0;
    if (wc.signals) {
      tick.signals = wc.signals->StatesAt(static_cast<double>(r->t_us + report_clock_us) * 1e-6);
      for (auto& kv : tick.signals) {  // next_change_us to the engine's clock
        if (kv.second.next_change_us) *kv.second.next_change_us -= report_clock_us;
      }
    }
    for (const auto& p : r->pedestrians) {
      if (!p.ground_m) continue;
      warn::PedestrianObservation o;
      o.id = p.track_id;
      o.t_us = r->t_us;
      o.position_m = *p.ground_m;
      o.sigma_m = wc.pedestrian_sigma_m;
      o.tentative = p.tentative;
      for (size_t h = 0; h < p.p_cross.size() && h < r->horizons_s.size(); ++h)
        o.p_cross.push_back({r->horizons_s[h], p.p_cross[h]});
      tick.pedestrians.push_back(std::move(o));
    }
    // Camera vehicle tracks and the OBU vehicles alive at this frame's time, paired one to one
    // (nearest first within fuse_radius_m: the MQTT object list uses the same rule): a pair is
    // the OBU's report (GNSS position, speed, heading) tagged with the camera track.
    std::vector<const core::Track*> camera;
    std::vector<cv::Point2d> camera_m, obu_m;
    for (const auto& t : r->tracks) {
      if (!SceneTrack(t) || !core::IsVehicle(t.cls)) continue;
      camera.push_back(&t);
      camera_m.push_back(config_.site->ground->ToM(features::FootPointPx(t.box)));
    }
    std::vector<io::VehicleReport> obu;
    if (reports_) obu = reports_->Vehicles(static_cast<double>(r->t_us + report_clock_us) * 1e-6);
    for (const auto& rep : obu) obu_m.push_back(rep.position_m);
    for (const VehiclePair& pair : PairVehicles(camera_m, obu_m, wc.fuse_radius_m)) {
      core::GroundVehicle g;
      if (pair.report < 0) {
        g.id = camera[pair.camera]->id;
        g.t_us = r->t_us;
        g.position_m = camera_m[pair.camera];
      } else {
        const io::VehicleReport& rep = obu[pair.report];
        auto [it, added] =
            obu_ids_.try_emplace(rep.id, core::kObuIdBase + static_cast<int64_t>(obu_ids_.size()));
        g.id = it->second;
        g.label = rep.id;
        g.from_obu = true;
        g.t_us = std::min<int64_t>(
            static_cast<int64_t>(std::llround(rep.t_s * 1e6)) - report_clock_us, r->t_us);
        g.position_m = rep.position_m;
        g.speed_mps = rep.speed_mps;
        g.heading_compass_deg = rep.heading_compass_deg;
        g.length_m = rep.length_m;
        g.width_m = rep.width_m;
        g.indicator = rep.indicator;
        g.fused_track_id = pair.camera >= 0 ? camera[pair.camera]->id : -1;
        if (pair.camera >= 0) ++stats_.obu_fused;
      }
      r->vehicles.push_back(g);
    }
    for (const auto& g : r->vehicles) {
      warn::VehicleObservation o;
      o.id = g.id;
      o.t_us = g.t_us;
      o.position_m = g.position_m;
      if (g.from_obu) {
        o.sigma_m = wc.obu_sigma_m;
        o.length_m = g.length_m;
        o.width_m = g.width_m;
        o.speed_mps = g.speed_mps;
        o.heading_compass_deg = g.heading_compass_deg;
        o.indicator = g.indicator;
        ++stats_.obu_vehicles;
      } else {
        o.sigma_m = wc.vehicle_sigma_m;
      }
      tick.vehicles.push_back(o);
    }
    r->warnings = warn_->Process(tick);
    r->active_warnings = warn_->ActiveConflicts();
    std::map<int64_t, std::string> labels;
    for (const auto& g : r->vehicles)
      if (g.from_obu) labels[g.id] = g.label;
    for (auto* list : {&r->warnings, &r->active_warnings})
      for (auto& e : *list) {
        const auto it = labels.find(e.vehicle_id);
        if (it != labels.end())
          e.vehicle_label = it->second;
        else
          for (const auto& [name, id] : obu_ids_)
            if (id == e.vehicle_id) e.vehicle_label = name;  // a vehicle gone since (cancel)
      }
    ++stats_.warn_ticks;
  } catch (const std::exception& e) {
    ++stats_.failures[kStageWarn];
    spdlog::warn("frame {}: warning stage failed: {}", r->frame_index, e.what());
  }
  stats_.total_ms[kStageWarn] += NowMs() - t0;
  ++stats_.calls[kStageWarn];
}

void Pipeline::Forget(int id) {
  last_pose_t_us_.erase(id);
  memory_.erase(id);
  if (pcnc_) pcnc_->Forget(id);
  if (metric_) metric_->Forget(id);
  orientation_.Forget(id);
#ifdef P2CWS_HAVE_TORCH
  if (intent_) intent_->Forget(id);
#endif
  ++stats_.tracks_freed;
}

void Pipeline::RetireTracks(const core::FrameResult& r) {
  for (const auto& t : r.tracks) {
    if (t.state != core::TrackState::kRemoved) continue;
    Forget(t.id);
    static_filter_.Forget(t.id);
  }
  // Ids that vanished without a removal (a tracker reset) must not hold memory forever.
  if (frame_counter_ % 64 == 0) {
    const int64_t stale_us = static_cast<int64_t>(config_.scene.stale_track_s * 1e6);
    // A track the tracker still has is not stale, even when no stage used it for a while (a
    // static "person" is posed but in no scene stage).
    std::set<int> alive;
    for (const auto& t : r.tracks)
      if (t.state != core::TrackState::kRemoved) alive.insert(t.id);
    std::vector<int> stale;
    for (const auto& [id, m] : memory_)
      if ((r.t_us - m.last_seen_us > stale_us || r.t_us < m.last_seen_us) && !alive.count(id))
        stale.push_back(id);
    for (const auto& [id, t] : last_pose_t_us_)
      if ((r.t_us - t > stale_us || r.t_us < t) && !memory_.count(id) && !alive.count(id))
        stale.push_back(id);
    for (int id : stale) Forget(id);
    // A static track is in no scene stage (its memory_ goes stale) but the tracker still has it:
    // its static state goes only with the track, or when it has not been seen for as long.
    static_filter_.ForgetUnseenSince(r.t_us - stale_us);
  }
}

core::FrameResult Pipeline::Process(const core::Frame& frame) {
  return Finish(frame, Detect(frame, frame_counter_));
}

core::FrameResult Pipeline::Finish(const core::Frame& frame, DetectOutcome detected) {
  core::FrameResult r;
  r.frame_index = frame.index;
  r.t_us = frame.t_us;
  r.unix_us = frame.unix_us;
  ++stats_.frames;
  if (frame.image_bgr.empty()) {
    ++stats_.failures[kStageDetect];
    return r;
  }
  if (detected.ran) {
    if (detected.ok) {
      r.detections = std::move(detected.detections);
    } else {
      ++stats_.failures[kStageDetect];
      spdlog::warn("frame {}: detector failed: {}", frame.index, detected.error);
    }
    stats_.total_ms[kStageDetect] += detected.ms;
    ++stats_.calls[kStageDetect];
  }
  const double t0 = NowMs();
  TrackStep(frame, detected.ran && detected.ok, &r);
  const bool tracked = tracking_ != nullptr;
  PoseStep(frame, tracked, &r);
  StaticStep(frame, &r);
  SceneStep(frame, &r);
  IntentStep(&r);
  WarnStep(&r);
  RetireTracks(r);
  ++frame_counter_;
  AdaptDetectInterval(detected.ran && detected.ok ? detected.ms : -1, NowMs() - t0);
  return r;
}

int NextDetectInterval(double detect_ms, double rest_ms, double period_ms, bool two_threads, int k,
                       int k_min, int k_max) {
  auto cost = [&](int n) {
    const double d = detect_ms / n;
    return two_threads ? std::max(d, 0.5 * (d + rest_ms)) : d + rest_ms;
  };
  k = std::clamp(k, k_min, k_max);
  if (cost(k) > 0.9 * period_ms) {
    for (int n = k + 1; n <= k_max; ++n)
      if (cost(n) <= 0.9 * period_ms) return n;
    return k_max;
  }
  if (k > k_min && cost(k - 1) <= 0.7 * period_ms) return k - 1;
  return k;
}

void Pipeline::AdaptDetectInterval(double detect_ms, double rest_ms) {
  const ScheduleConfig& sc = config_.schedule;
  if (!config_.live || sc.detect_every_n_frames_max <= sc.detect_every_n_frames ||
      !(config_.source_fps > 0))
    return;
  // Exponential averages over about ten frames; the first value starts them. The detector's
  // first call is left out: it includes the model's warm-up (200+ ms measured at 1080p30).
  auto average = [](double* avg, double x) { *avg = *avg < 0 ? x : *avg + 0.1 * (x - *avg); };
  if (detect_ms >= 0 && detect_samples_++ == 0) detect_ms = -1;
  if (detect_ms >= 0) average(&detect_ema_ms_, detect_ms);
  average(&rest_ema_ms_, rest_ms);
  if (detect_ema_ms_ < 0) return;
  const int k = NextDetectInterval(detect_ema_ms_, rest_ema_ms_, 1000.0 / config_.source_fps,
                                   pose_helper_ != nullptr, detect_interval_.load(),
                                   sc.detect_every_n_frames, sc.detect_every_n_frames_max);
  if (k != detect_interval_.load()) {
    spdlog::info(
        "pipeline: detector every {} frame(s) (detect {:.1f} ms, rest {:.1f} ms per frame, "
        "source period {:.1f} ms)",
        k, detect_ema_ms_, rest_ema_ms_, 1000.0 / config_.source_fps);
    detect_interval_ = k;
  }
  stats_.detect_interval = k;
  stats_.detect_interval_max_seen = std::max(stats_.detect_interval_max_seen, k);
}

}  // namespace p2cws::pipeline
