// The whole per-frame chain on real footage: deterministic, robust to bad frames, poses tied to
// track ids.
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "io/json.h"
#include "service/pipeline.h"

namespace p2cws::service {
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

TEST(Pipeline, BadFrameIsCountedAndSkipped) {
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto p = Pipeline::Create(LitePipeline());
  core::Frame empty;  // e.g. an undecodable frame that reached the pipeline
  empty.index = 0;
  const auto r = p->Process(empty);
  EXPECT_TRUE(r.detections.empty());
  EXPECT_EQ(p->Stats().failures[kStageDetect], 1);
  core::Frame grey{cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)), 1, 100000};
  EXPECT_NO_THROW(p->Process(grey));
}

TEST(PipelineConfig, ErrorsNameFileAndKey) {
  const std::string path = ::testing::TempDir() + "/p2cws_bad_config.yaml";
  {
    std::ofstream(path) << "detector:\n  score_treshold: 0.4\n";
  }
  try {
    LoadPipelineConfig(path);
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("score_treshold"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  {
    std::ofstream(path) << "schedule: {detect_every_n_frames: [1\n";
  }
  EXPECT_THROW(LoadPipelineConfig(path), core::Error);
  EXPECT_THROW(LoadPipelineConfig("/nonexistent.yaml"), core::Error);
  // The shipped demo site config loads.
  EXPECT_NO_THROW(LoadPipelineConfig(std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml"));
}

}  // namespace
}  // namespace p2cws::service
