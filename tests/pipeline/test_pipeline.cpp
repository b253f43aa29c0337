// The whole per-frame chain on real footage: deterministic, robust to bad frames, poses tied to
// track ids.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <opencv2/videoio.hpp>
#include <set>
#include <thread>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/geometry2d.h"
#include "io/json.h"
#include "pipeline/pipeline.h"
#include "track/tracker.h"

namespace p2cws::pipeline {
namespace {

std::vector<core::Frame> DemoFrames(int n) {
  std::vector<core::Frame> frames;
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat img;
  for (int i = 0; i < n && cap.read(img); ++i) {
    frames.push_back({img.clone(), i, static_cast<int64_t>(i * 100000)});  // 10 fps
  }
  return frames;
}

PipelineConfig LitePipeline() {
  PipelineConfig c;
  c.pose.variant = "lite";
  c.source_fps = 10;
  return c;
}

TEST(Pipeline, DeterministicOverRepeatedRuns) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const auto frames = DemoFrames(8);
  ASSERT_EQ(frames.size(), 8u);
  std::string first, second;
  for (std::string* out : {&first, &second}) {
    auto p = Pipeline::Create(LitePipeline());
    for (const auto& f : frames) *out += io::ToJson(p->Process(f)).dump() + "\n";
  }
  EXPECT_EQ(first, second);
}

TEST(Pipeline, TracksPersistAndPosesCarryTrackIds) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto p = Pipeline::Create(LitePipeline());
  std::map<int, int> frames_confirmed;  // track id -> frames in which it was confirmed
  int poses_with_id = 0, poses = 0;
  for (const auto& f : DemoFrames(30)) {
    const auto r = p->Process(f);
    std::set<int> confirmed;
    for (const auto& t : r.tracks) {
      if (t.state == core::TrackState::kConfirmed) {
        ++frames_confirmed[t.id];
        confirmed.insert(t.id);
      }
    }
    for (const auto& pose : r.poses) {
      ++poses;
      if (pose.track_id >= 0) ++poses_with_id;
      EXPECT_TRUE(confirmed.count(pose.track_id)) << "pose for a track that is not confirmed";
    }
  }
  // vtest.avi's first 3 s: at least 4 people walk through in full view the whole time.
  int long_tracks = 0;
  for (const auto& [id, n] : frames_confirmed) long_tracks += n >= 25;
  EXPECT_GE(long_tracks, 4);
  EXPECT_GT(poses, 60);
  EXPECT_EQ(poses_with_id, poses);
  EXPECT_EQ(p->Stats().failures[kStageDetect], 0);
}

TEST(Pipeline, PoseRateIsLimitedPerTrack) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  PipelineConfig c = LitePipeline();
  c.source_fps = 30;  // pretend the frames come at 30 fps: 15 Hz is every second frame
  auto p = Pipeline::Create(c);
  std::map<int, std::vector<int64_t>> pose_frames;  // track id -> frames with a pose
  auto frames = DemoFrames(12);
  for (auto& f : frames) {
    f.t_us = f.index * 1000000 / 30;
    for (const auto& pose : p->Process(f).poses) pose_frames[pose.track_id].push_back(f.index);
  }
  ASSERT_FALSE(pose_frames.empty());
  for (const auto& [id, fr] : pose_frames) {
    for (size_t i = 1; i < fr.size(); ++i) EXPECT_GE(fr[i] - fr[i - 1], 2) << "track " << id;
  }
  EXPECT_GT(p->Stats().poses_skipped_rate, 0);
}

// pose_far_rate_hz: on the demo site, pedestrians whose foot point is more than 3 m from cw1
// get a pose at most every 0.5 s (2 Hz), those near it on every frame (15 Hz on 10 fps).
TEST(Pipeline, PoseRateIsLowerAwayFromTheCrosswalk) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  PipelineConfig c = LoadRunConfig(std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml", "");
  c.source_fps = 10;
  c.pose.variant = "lite";
  c.pose.min_pose_score = 0;  // every crop gives a pose: a pose in the result = a crop run
  c.intent.enabled = false;
  c.schedule.pose_far_rate_hz = 2;
  c.schedule.pose_near_crosswalk_m = 3;
  auto p = Pipeline::Create(c);
  const core::Polygon2d& cw = c.site->crosswalks.at(0).polygon_m;
  std::map<int, int64_t> last_far_pose;  // track id -> frame of its last pose while far
  int near_poses = 0, far_poses = 0, near_skipped = 0;
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat img;
  for (int i = 0; i < 200 && cap.read(img); ++i) {
    const auto r = p->Process({img.clone(), i, static_cast<int64_t>(i) * 100000});
    std::set<int> posed;
    for (const auto& pose : r.poses) posed.insert(pose.track_id);
    for (const auto& t : r.tracks) {
      // Reported tracks, and tentative ones (posed when near a road: docs/WARNINGS.md,
      // "Tentative pedestrians"), whose near-crosswalk skips are not checked.
      const bool tentative = t.state == core::TrackState::kTentative && t.frames_since_update == 0;
      if (!(track::IsReported(t) || tentative) || t.cls != core::ObjectClass::kPerson ||
          t.box.h < 24)
        continue;
      const cv::Point2d foot_px(t.box.x + t.box.w / 2, t.box.y + t.box.h);
      const double d = core::DistancePointPolygon(c.site->ground->ToM(foot_px), cw);
      if (d <= 3 && tentative) continue;
      if (d <= 3) {
        if (posed.count(t.id))
          ++near_poses;
        else
          ++near_skipped;
      } else if (posed.count(t.id)) {
        ++far_poses;
        const auto it = last_far_pose.find(t.id);
        if (it != last_far_pose.end()) {
          EXPECT_GE(i - it->second, 5) << "track " << t.id;
        }
        last_far_pose[t.id] = i;
      }
    }
  }
  // Near the crosswalk every reported pedestrian is posed on every frame (the budget of 32 is
  // never reached in vtest); a far one whose last pose was taken while near may be posed again
  // within 0.5 s once, so only "far after far" gaps are checked above.
  EXPECT_GT(near_poses, 20);
  EXPECT_EQ(near_skipped, 0);
  EXPECT_GT(far_poses, 20);
  EXPECT_EQ(p->Stats().poses_far, far_poses);
  // Steady state 4 of 5 far frames are skipped (fewer around a track's first and last pose).
  EXPECT_GT(p->Stats().poses_skipped_rate, 3 * far_poses);
}

// The adaptive detect interval, by hand: a 30 fps source (33.3 ms; 90 % = 30 ms, 70 % = 23.3).
TEST(DetectInterval, SmallestIntervalThatFitsThenBackOneStepWithHysteresis) {
  const double period = 1000.0 / 30;
  // One thread, detect 40 + rest 20: k=1 60, k=2 40, k=3 33.3, k=4 30 (fits 30.0).
  EXPECT_EQ(NextDetectInterval(40, 20, period, false, 1, 1, 6), 4);
  EXPECT_EQ(NextDetectInterval(40, 20, period, false, 1, 1, 3), 3);  // capped
  // Two threads: k=1 max(40, 30) = 40; k=2 max(20, 20) = 20 fits.
  EXPECT_EQ(NextDetectInterval(40, 20, period, true, 1, 1, 6), 2);
  // At k=2 with two threads (20 ms): k=1 would cost 40 > 23.3: stay.
  EXPECT_EQ(NextDetectInterval(40, 20, period, true, 2, 1, 6), 2);
  // The load fell (detect 30, rest 10): k=1 costs max(30, 20) = 30 > 23.3 (70 %): stay at 2;
  // detect 20: k=1 costs 20 <= 23.3: back to 1.
  EXPECT_EQ(NextDetectInterval(30, 10, period, true, 2, 1, 6), 2);
  EXPECT_EQ(NextDetectInterval(20, 10, period, true, 2, 1, 6), 1);
  // Never below the configured interval, never above the maximum.
  EXPECT_EQ(NextDetectInterval(1, 1, period, false, 1, 2, 4), 2);
  EXPECT_EQ(NextDetectInterval(500, 100, period, false, 2, 2, 4), 4);
}

// A detector that takes 60 ms on a 30 fps live source: the interval grows (the tracker predicts
// in between); the same pipeline offline, or live without a maximum, detects on every frame.
class SlowDetector : public detect::Detector {
 public:
  std::vector<core::Detection> Detect(const cv::Mat&) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
    ++calls;
    core::Detection d;
    d.box = {100.f + 3.f * calls, 100.f, 40.f, 100.f};
    d.cls = core::ObjectClass::kPerson;
    d.score = 0.9f;
    return {d};
  }
  std::string Name() const override { return "slow"; }
  int calls = 0;
};

TEST(DetectInterval, GrowsOnALiveSourceWhenTheDetectorIsTooSlow) {
  const cv::Mat img(120, 160, CV_8UC3, cv::Scalar(0, 0, 0));
  for (const bool live : {true, false}) {
    PipelineConfig c;
    c.schedule.pose = false;
    c.schedule.detect_every_n_frames_max = 4;
    c.source_fps = 30;
    c.live = live;
    auto det = std::make_unique<SlowDetector>();
    SlowDetector* raw = det.get();
    auto p = Pipeline::Create(c, std::move(det));
    for (int k = 0; k < 24; ++k) p->Process({img, k, k * 33333});
    if (live) {
      // 60 ms alone is 1.8 periods: k=2 costs 30 ms (at the 90 % line), so 2 or 3.
      EXPECT_GE(p->Stats().detect_interval, 2);
      EXPECT_LE(p->Stats().detect_interval, 4);
      EXPECT_LE(raw->calls, 14);
      EXPECT_EQ(p->Stats().detector_frames_predicted, 24 - raw->calls);
    } else {
      EXPECT_EQ(raw->calls, 24);
      EXPECT_EQ(p->Stats().detect_interval, 1);
    }
  }
}

TEST(Pipeline, BadFrameIsCountedAndSkipped) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto p = Pipeline::Create(LitePipeline());
  core::Frame empty;  // e.g. an undecodable frame that reached the pipeline
  empty.index = 0;
  const auto r = p->Process(empty);
  EXPECT_TRUE(r.detections.empty());
  EXPECT_EQ(p->Stats().failures[kStageDetect], 1);
  // The next, good frame is processed normally: a flat grey image holds nobody.
  core::Frame grey{cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)), 1, 100000};
  const auto g = p->Process(grey);
  EXPECT_EQ(g.frame_index, 1);
  EXPECT_EQ(g.t_us, 100000);
  EXPECT_TRUE(g.detections.empty());
  EXPECT_TRUE(g.tracks.empty());
  EXPECT_TRUE(g.poses.empty());
  EXPECT_EQ(p->Stats().frames, 2);
  EXPECT_EQ(p->Stats().failures[kStageDetect], 1);  // no new failure
  EXPECT_EQ(p->Stats().calls[kStageDetect], 1);     // the detector ran on the grey frame only
  EXPECT_EQ(p->Stats().failures[kStageTrack], 0);
}

// Tracks as the pipeline reports them, compared field by field.
void ExpectSameTracks(const std::vector<core::Track>& got, const std::vector<core::Track>& want,
                      int64_t frame) {
  ASSERT_EQ(got.size(), want.size()) << "frame " << frame;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].id, want[i].id) << "frame " << frame;
    EXPECT_EQ(got[i].state, want[i].state) << "frame " << frame << " track " << got[i].id;
    EXPECT_EQ(got[i].frames_since_update, want[i].frames_since_update) << "frame " << frame;
    EXPECT_EQ(got[i].hits, want[i].hits) << "frame " << frame << " track " << got[i].id;
    EXPECT_FLOAT_EQ(got[i].box.x, want[i].box.x) << "frame " << frame << " track " << got[i].id;
    EXPECT_FLOAT_EQ(got[i].box.y, want[i].box.y) << "frame " << frame << " track " << got[i].id;
    EXPECT_FLOAT_EQ(got[i].box.w, want[i].box.w) << "frame " << frame << " track " << got[i].id;
    EXPECT_FLOAT_EQ(got[i].box.h, want[i].box.h) << "frame " << frame << " track " << got[i].id;
  }
}

// detect_every_n_frames = 3: the detector runs on frames 0, 3, 6, 9 only; in between the
// tracker extrapolates (Predict), it is not updated with an empty detection list (which would
// age every track towards `lost`). Checked against a tracker driven by hand with the
// pipeline's own detections, and against constant-velocity motion of the boxes.
TEST(Pipeline, DetectorEveryThirdFrameTrackerPredictsInBetween) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  PipelineConfig c = LitePipeline();
  c.schedule.detect_every_n_frames = 3;
  c.schedule.pose = false;
  c.tracker_yaml = "{high_score: 0.35, new_track_score: 0.4, low_score: 0.2, frame_rate_hz: 10}";
  auto p = Pipeline::Create(c);
  auto reference = track::MultiClassTracker::Create(
      track::LoadMultiClassTrackerConfig(YAML::Load(c.tracker_yaml), "test"));
  std::vector<core::Track> previous;
  int predicted_frames_with_tracks = 0;
  for (const auto& f : DemoFrames(12)) {
    const auto r = p->Process(f);
    const bool detector_frame = f.index % 3 == 0;
    std::vector<core::Track> want;
    if (detector_frame) {
      EXPECT_GE(r.detections.size(), 3u) << "frame " << f.index;  // vtest: people in view
      want = reference->Update(r.detections, f.t_us);
    } else {
      EXPECT_TRUE(r.detections.empty()) << "frame " << f.index;
      want = reference->Predict(f.t_us);
    }
    ExpectSameTracks(r.tracks, want, f.index);
    if (!detector_frame && f.index % 3 == 1) {
      // The frame after an update: the same tracks, each box moved by its velocity over
      // 0.1 s, same size, and still reported (confirmed, updated by the last detector frame).
      ASSERT_EQ(r.tracks.size(),
                previous.size() - std::count_if(previous.begin(), previous.end(),
                                                [](const core::Track& t) {
                                                  return t.state == core::TrackState::kRemoved;
                                                }))
          << "frame " << f.index;
      std::map<int, core::Track> before;
      for (const auto& t : previous) before[t.id] = t;
      for (const auto& t : r.tracks) {
        ASSERT_TRUE(before.count(t.id)) << "new track " << t.id << " on a predicted frame";
        const core::Track& b = before[t.id];
        EXPECT_EQ(t.state, b.state) << t.id;
        EXPECT_NEAR(t.box.CenterX(), b.box.CenterX() + b.vx_pxps * 0.1f, 0.05f) << t.id;
        EXPECT_NEAR(t.box.CenterY(), b.box.CenterY() + b.vy_pxps * 0.1f, 0.05f) << t.id;
      }
      predicted_frames_with_tracks +=
          std::count_if(r.tracks.begin(), r.tracks.end(),
                        [](const core::Track& t) { return track::IsReported(t); }) >= 3;
    }
    previous = r.tracks;
  }
  EXPECT_GE(predicted_frames_with_tracks, 2);  // frames 4, 7, 10: >= 3 people each
  EXPECT_EQ(p->Stats().frames, 12);
  EXPECT_EQ(p->Stats().calls[kStageDetect], 4);
  EXPECT_EQ(p->Stats().calls[kStageTrack], 12);
  EXPECT_EQ(p->Stats().failures[kStageDetect], 0);
}

// max_poses_per_frame = 2 with no rate limit: each frame, BlazePose runs on the two tallest
// reported pedestrian boxes (>= pose_min_box_height_px), the others are counted as skipped.
TEST(Pipeline, PoseBudgetGoesToTheTallestBoxes) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-lite.onnx"));
  PipelineConfig c = LitePipeline();
  c.schedule.max_poses_per_frame = 2;
  c.schedule.pose_rate_hz = 0;
  auto p = Pipeline::Create(c);
  int64_t skipped = 0, attempted = 0, poses = 0;
  for (const auto& f : DemoFrames(6)) {
    const auto r = p->Process(f);
    std::vector<core::Track> eligible;
    for (const auto& t : r.tracks) {
      if (track::IsReported(t) && t.cls == core::ObjectClass::kPerson &&
          t.box.h >= c.schedule.pose_min_box_height_px) {
        eligible.push_back(t);
      }
    }
    std::stable_sort(eligible.begin(), eligible.end(),
                     [](const core::Track& a, const core::Track& b) { return a.box.h > b.box.h; });
    const size_t budget = std::min<size_t>(2, eligible.size());
    attempted += static_cast<int64_t>(budget);
    skipped += static_cast<int64_t>(eligible.size() - budget);
    EXPECT_LE(r.poses.size(), budget) << "frame " << f.index;
    for (const auto& pose : r.poses) {
      // Each pose is one of the two tallest boxes, with that track's id and exact box.
      bool found = false;
      for (size_t k = 0; k < budget; ++k) {
        if (eligible[k].id == pose.track_id) {
          found = true;
          EXPECT_FLOAT_EQ(pose.person_box.h, eligible[k].box.h);
          EXPECT_FLOAT_EQ(pose.person_box.x, eligible[k].box.x);
        }
      }
      EXPECT_TRUE(found) << "frame " << f.index << ": pose for track " << pose.track_id
                         << ", not one of the two tallest";
    }
    poses += static_cast<int64_t>(r.poses.size());
  }
  EXPECT_GT(skipped, 0) << "the budget never bit: the test needs frames with > 2 people";
  EXPECT_EQ(p->Stats().poses_skipped_budget, skipped);
  EXPECT_EQ(p->Stats().calls[kStagePose], attempted);
  EXPECT_EQ(p->Stats().poses_skipped_rate, 0);
  EXPECT_GE(poses, attempted - 2);  // BlazePose finds the tall, well-lit walkers
}

// Budget 0: no pose at all, every eligible box counted as skipped by the budget.
TEST(Pipeline, ZeroPoseBudgetEstimatesNothing) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-lite.onnx"));
  PipelineConfig c = LitePipeline();
  c.schedule.max_poses_per_frame = 0;
  c.schedule.pose_rate_hz = 0;
  auto p = Pipeline::Create(c);
  int64_t eligible = 0;
  for (const auto& f : DemoFrames(3)) {
    const auto r = p->Process(f);
    EXPECT_TRUE(r.poses.empty());
    for (const auto& t : r.tracks) {
      eligible += track::IsReported(t) && t.cls == core::ObjectClass::kPerson &&
                  t.box.h >= c.schedule.pose_min_box_height_px;
    }
  }
  EXPECT_EQ(p->Stats().poses_skipped_budget, eligible);
  EXPECT_EQ(p->Stats().calls[kStagePose], 0);
}

// configs/realtime-2core.yaml layered over the demo site (`p2cws run --site --config`): its two
// keys change, the site's other detector and pose keys stay.
TEST(PipelineConfig, Realtime2CorePresetChangesOnlyItsKeys) {
  const std::string root = P2CWS_SOURCE_DIR;
  const PipelineConfig site = LoadRunConfig(root + "/sites/vtest.yaml", "");
  const PipelineConfig fast =
      LoadRunConfig(root + "/sites/vtest.yaml", root + "/configs/realtime-2core.yaml");
  EXPECT_EQ(fast.detector.input_width, 512);
  EXPECT_EQ(fast.detector.input_height, 384);
  EXPECT_EQ(fast.pose.variant, "lite");
  EXPECT_EQ(site.pose.variant, "full");
  EXPECT_EQ(site.detector.input_height, 512);
  EXPECT_FLOAT_EQ(fast.detector.score_threshold, site.detector.score_threshold);
  EXPECT_FLOAT_EQ(fast.detector.score_threshold, 0.2f);  // the site's, not the default 0.3
  EXPECT_FLOAT_EQ(fast.pose.roi_scale, site.pose.roi_scale);
  EXPECT_EQ(fast.schedule.detect_every_n_frames, 1);  // detection on every frame
  ASSERT_TRUE(fast.site);
  EXPECT_EQ(fast.site->crosswalks.size(), site.site->crosswalks.size());
}

TEST(PipelineConfig, ErrorsNameFileAndKey) {
  const std::string path = ::testing::TempDir() + "/p2cws_bad_config.yaml";
  { std::ofstream(path) << "detector:\n  score_treshold: 0.4\n"; }
  try {
    LoadPipelineConfig(path);
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("score_treshold"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  { std::ofstream(path) << "schedule: {detect_every_n_frames: [1\n"; }
  EXPECT_THROW(LoadPipelineConfig(path), core::Error);
  EXPECT_THROW(LoadPipelineConfig("/nonexistent.yaml"), core::Error);
  // The shipped demo site config loads, with the values it writes out.
  const PipelineConfig demo =
      LoadPipelineConfig(std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml");
  EXPECT_EQ(demo.detector.kind, "centernet");
  EXPECT_EQ(demo.detector.input_width, 512);
  EXPECT_FLOAT_EQ(demo.detector.score_threshold, 0.2f);
  EXPECT_EQ(demo.pose.variant, "full");
  EXPECT_EQ(demo.schedule.max_poses_per_frame, 32);
  EXPECT_DOUBLE_EQ(demo.schedule.pose_rate_hz, 15);
  const YAML::Node tracker = YAML::Load(demo.tracker_yaml);
  EXPECT_FLOAT_EQ(tracker["high_score"].as<float>(), 0.35f);
  EXPECT_FLOAT_EQ(tracker["new_track_score"].as<float>(), 0.4f);

  // Non-default values reach the config (a loader that ignored the file would give defaults).
  {
    std::ofstream(path)
        << "detector: {score_threshold: 0.45, max_detections: 7}\n"
           "pose: {variant: lite, roi_scale: 1.5}\n"
           "schedule: {detect_every_n_frames: 3, pose: false, "
           "pose_min_box_height_px: 40, max_poses_per_frame: 5, pose_rate_hz: 7.5}\n"
           "tracking: false\n";
  }
  const PipelineConfig c = LoadPipelineConfig(path);
  EXPECT_FLOAT_EQ(c.detector.score_threshold, 0.45f);
  EXPECT_EQ(c.detector.max_detections, 7);
  EXPECT_EQ(c.pose.variant, "lite");
  EXPECT_FLOAT_EQ(c.pose.roi_scale, 1.5f);
  EXPECT_EQ(c.schedule.detect_every_n_frames, 3);
  EXPECT_FALSE(c.schedule.pose);
  EXPECT_FLOAT_EQ(c.schedule.pose_min_box_height_px, 40.f);
  EXPECT_EQ(c.schedule.max_poses_per_frame, 5);
  EXPECT_DOUBLE_EQ(c.schedule.pose_rate_hz, 7.5);
  EXPECT_FALSE(c.tracking);
  EXPECT_EQ(c.config_path, path);
  // Out-of-range schedule values name the key.
  for (const char* bad :
       {"schedule: {detect_every_n_frames: 0}\n", "schedule: {max_poses_per_frame: -1}\n",
        "schedule: {pose_rate_hz: 2000}\n"}) {
    std::ofstream(path) << bad;
    try {
      LoadPipelineConfig(path);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const core::Error& e) {
      const std::string key = std::string(bad).substr(11, std::string(bad).find(':', 11) - 11);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace p2cws::pipeline

namespace p2cws::pipeline {
namespace {

// A detector that replays scripted boxes: two people walking right at 10 px per frame, and that
// throws on the frames it is told to (a model failing mid-run).
class ScriptedDetector : public detect::Detector {
 public:
  explicit ScriptedDetector(std::set<int> fail_on) : fail_on_(std::move(fail_on)) {}
  std::vector<core::Detection> Detect(const cv::Mat&) override {
    const int k = calls_++;
    if (fail_on_.count(k)) throw core::Error("scripted detector failure");
    std::vector<core::Detection> d(2);
    for (int i = 0; i < 2; ++i) {
      d[i].box = {100.f + 10.f * k, 100.f + 150.f * i, 40.f, 100.f};
      d[i].cls = core::ObjectClass::kPerson;
      d[i].score = 0.9f;
    }
    return d;
  }
  std::string Name() const override { return "scripted"; }

 private:
  std::set<int> fail_on_;
  int calls_ = 0;
};

// The detector fails on frames 6 and 7 in the middle of two confirmed tracks: the tracker
// predicts them on (same ids, boxes moving on at their velocity), and the next detections
// continue the same tracks — nobody is dropped and re-created.
TEST(Pipeline, DetectorFailureMidTrackPredictsInsteadOfDroppingTracks) {
  PipelineConfig c;
  c.schedule.pose = false;
  c.source_fps = 10;
  c.tracker_yaml = "{frame_rate_hz: 10}";
  auto p = Pipeline::Create(c, std::make_unique<ScriptedDetector>(std::set<int>{6, 7}));
  const cv::Mat img(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  std::set<int> ids_before, ids_after;
  std::map<int, core::Track> at5;
  for (int k = 0; k < 12; ++k) {
    const auto r = p->Process({img, k, k * 100000});
    std::set<int> reported;
    for (const auto& t : r.tracks)
      if (track::IsReported(t)) reported.insert(t.id);
    if (k == 5) {
      ids_before = reported;
      for (const auto& t : r.tracks) at5[t.id] = t;
    }
    if (k == 6 || k == 7) {
      EXPECT_TRUE(r.detections.empty());
      // Both tracks still there, predicted: confirmed, same ids, boxes moved on by ~10 px/frame.
      std::set<int> alive;
      for (const auto& t : r.tracks) {
        if (t.state == core::TrackState::kRemoved) continue;
        alive.insert(t.id);
        ASSERT_TRUE(at5.count(t.id)) << "a new track on a failed frame";
        EXPECT_EQ(t.state, core::TrackState::kConfirmed) << t.id;
        EXPECT_NEAR(t.box.x, at5[t.id].box.x + 10.f * (k - 5), 2.f) << t.id << " frame " << k;
      }
      EXPECT_EQ(alive, ids_before) << "frame " << k;
    }
    if (k == 11) ids_after = reported;
  }
  ASSERT_EQ(ids_before.size(), 2u);
  EXPECT_EQ(ids_after, ids_before);  // the same two tracks continue after the failure
  EXPECT_EQ(p->Stats().failures[kStageDetect], 2);
  EXPECT_EQ(p->Stats().detector_frames_predicted, 2);
}

}  // namespace
}  // namespace p2cws::pipeline
