// DetectAhead (service/detect_ahead.h): the pipeline on two threads gives exactly the results
// of Pipeline::Process(), frame by frame, on the real demo video with the demo site (detection,
// tracking, pose, scene, intention, warnings), including an undecodable frame and a detector
// failure in the middle; the helper thread really runs pose crops; nothing hangs when the
// object is destroyed with frames still queued.
#include <gtest/gtest.h>

#include <opencv2/videoio.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/test_paths.h"
#include "core/error.h"
#include "io/json.h"
#include "pipeline/detect_ahead.h"
#include "pipeline/pipeline.h"

namespace p2cws::pipeline {
namespace {

std::vector<core::Frame> DemoFrames(int first, int n) {
  std::vector<core::Frame> frames;
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat img;
  for (int i = 0; i < first + n && cap.read(img); ++i) {
    if (i >= first) frames.push_back({img.clone(), i, static_cast<int64_t>(i) * 100000});
  }
  return frames;
}

PipelineConfig DemoSiteConfig() {
  PipelineConfig c = LoadRunConfig(std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml", "");
  c.source_fps = 10;
  return c;
}

// Replays detections recorded from the real detector, one list per call, instantly (so the
// helper thread is free to take pose crops), and throws on the calls in `fail_on`.
class ReplayDetector : public detect::Detector {
 public:
  ReplayDetector(std::vector<std::vector<core::Detection>> lists, std::set<int> fail_on)
      : lists_(std::move(lists)), fail_on_(std::move(fail_on)) {}
  std::vector<core::Detection> Detect(const cv::Mat&) override {
    const int k = calls_++;
    if (fail_on_.count(k)) throw core::Error("replayed detector failure");
    return lists_.at(static_cast<size_t>(k));
  }
  std::string Name() const override { return "replay"; }

 private:
  std::vector<std::vector<core::Detection>> lists_;
  std::set<int> fail_on_;
  int calls_ = 0;
};

std::vector<std::string> Sequential(Pipeline* p, const std::vector<core::Frame>& frames) {
  std::vector<std::string> out;
  out.reserve(frames.size());
  for (const auto& f : frames) out.push_back(io::ToJson(p->Process(f)).dump());
  return out;
}

// The loop of the header's example: one frame in detection while the one before is finished.
std::vector<std::string> Ahead(Pipeline* p, const std::vector<core::Frame>& frames,
                               std::vector<int64_t>* order = nullptr) {
  std::vector<std::string> out;
  DetectAhead ahead(p);
  auto next = [&] {
    DetectAhead::Result r = ahead.Next();
    if (order) order->push_back(r.frame.index);
    EXPECT_EQ(r.result.frame_index, r.frame.index);
    out.push_back(io::ToJson(r.result).dump());
  };
  for (const auto& f : frames) {
    ahead.Push(f);
    if (ahead.Pending() > 1) next();
  }
  while (ahead.Pending() > 0) next();
  return out;
}

void ExpectSameFrames(const std::vector<std::string>& got, const std::vector<std::string>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], want[i]) << "frame " << i;
}

// vtest frames 120-159 (people walking near cw1): the real CenterNet on the helper thread, the
// site's full pipeline on the caller's. Frame 10 of the list is made undecodable.
TEST(DetectAhead, SameResultsAsProcessOnTheDemoSite) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  auto frames = DemoFrames(120, 40);
  ASSERT_EQ(frames.size(), 40u);
  frames[10].image_bgr = cv::Mat();
  const PipelineConfig c = DemoSiteConfig();
  auto seq = Pipeline::Create(c);
  const auto want = Sequential(seq.get(), frames);
  auto two = Pipeline::Create(c);
  std::vector<int64_t> order;
  const auto got = Ahead(two.get(), frames, &order);
  ExpectSameFrames(got, want);
  ASSERT_EQ(order.size(), frames.size());
  for (size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], frames[i].index);
  // The same counters: every frame, detector call, crop and failure accounted once.
  const PipelineStats& a = seq->Stats();
  const PipelineStats& b = two->Stats();
  EXPECT_EQ(b.frames, a.frames);
  EXPECT_EQ(b.calls, a.calls);
  EXPECT_EQ(b.failures, a.failures);
  EXPECT_EQ(b.failures[kStageDetect], 1);  // the empty frame
  EXPECT_EQ(b.intent_estimates, a.intent_estimates);
  EXPECT_EQ(b.pedestrian_rows, a.pedestrian_rows);
  EXPECT_GT(b.calls[kStagePose], 150);  // ~5 people posed per frame: a real pose workload
  EXPECT_EQ(a.poses_by_helper, 0);
}

// With detection instant (recorded lists), the helper thread is idle when the caller opens the
// pose crops and takes some: the results still equal Process(). A detector failure on call 7
// goes through the outcome to the same tracker prediction as in Process().
TEST(DetectAhead, HelperThreadTakesPoseCropsAndResultsStayTheSame) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const auto frames = DemoFrames(120, 30);
  ASSERT_EQ(frames.size(), 30u);
  PipelineConfig c = DemoSiteConfig();
  std::vector<std::vector<core::Detection>> lists;
  {
    auto det = detect::Detector::Create(c.detector);
    for (const auto& f : frames) lists.push_back(det->Detect(f.image_bgr));
  }
  auto seq = Pipeline::Create(c, std::make_unique<ReplayDetector>(lists, std::set<int>{7}));
  const auto want = Sequential(seq.get(), frames);
  auto two = Pipeline::Create(c, std::make_unique<ReplayDetector>(lists, std::set<int>{7}));
  const auto got = Ahead(two.get(), frames);
  ExpectSameFrames(got, want);
  EXPECT_EQ(two->Stats().failures[kStageDetect], 1);
  EXPECT_EQ(two->Stats().detector_frames_predicted, 1);
  EXPECT_EQ(two->Stats().calls[kStagePose], seq->Stats().calls[kStagePose]);
  // 30 frames x ~5 crops of BlazePose full (~7 ms each) while the helper has nothing else to do.
  EXPECT_GT(two->Stats().poses_by_helper, 0);
  EXPECT_LT(two->Stats().poses_by_helper, two->Stats().calls[kStagePose]);
}

TEST(DetectAhead, DestroyedWithFramesQueuedAndNextOnEmptyThrows) {
  PipelineConfig c;
  c.schedule.pose = false;
  c.source_fps = 10;
  auto p = Pipeline::Create(c, std::make_unique<ReplayDetector>(
                                   std::vector<std::vector<core::Detection>>(8), std::set<int>{}));
  const cv::Mat img(120, 160, CV_8UC3, cv::Scalar(0, 0, 0));
  {
    DetectAhead ahead(p.get());
    EXPECT_THROW(ahead.Next(), core::Error);
    for (int k = 0; k < 4; ++k) ahead.Push({img, k, k * 100000});
    EXPECT_EQ(ahead.Pending(), 4u);
    const auto r = ahead.Next();
    EXPECT_EQ(r.frame.index, 0);
  }  // three frames never finished: the helper is stopped and joined, no hang
  EXPECT_EQ(p->Stats().frames, 1);
  // The pipeline is still usable on its own, and its sequence numbers continue.
  EXPECT_EQ(p->NextSequence(), 1);
  p->Process({img, 4, 400000});
  EXPECT_EQ(p->Stats().frames, 2);
}

}  // namespace
}  // namespace p2cws::pipeline
