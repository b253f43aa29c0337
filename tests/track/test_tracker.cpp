// Track life-cycle rules of both trackers, the class-group split, and the golden TUD-Campus
// runs (SORT's published row; the default tracker beating it).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/test_paths.h"
#include "core/paths.h"
#include "track/mot_format.h"
#include "track/mot_metrics.h"
#include "track/mot_runner.h"
#include "track/tracker.h"

namespace p2cws::track {
namespace {

using core::ObjectClass;
using core::TrackState;

constexpr int64_t kFrameUs = 40'000;  // 25 Hz

core::Detection Det(float x, float y, float score = 0.9f, ObjectClass cls = ObjectClass::kPerson,
                    float w = 40, float h = 100) {
  core::Detection d;
  d.box = {x, y, w, h};
  d.score = score;
  d.cls = cls;
  return d;
}

TrackerConfig At25Hz(TrackerConfig c) {
  c.frame_rate_hz = 25;
  return c;
}

// Drives a tracker frame by frame.
class Driver {
 public:
  explicit Driver(const TrackerConfig& c) : tracker_(CreateTracker(At25Hz(c))) {}
  std::vector<core::Track> Step(const std::vector<core::Detection>& dets) {
    return last_ = tracker_->Update(dets, frame_++ * kFrameUs);
  }
  const core::Track* Find(int id) const {
    for (const auto& t : last_) {
      if (t.id == id) return &t;
    }
    return nullptr;
  }
  int NumReported() const {
    int n = 0;
    for (const auto& t : last_) n += IsReported(t);
    return n;
  }
  Tracker& tracker() { return *tracker_; }

 private:
  std::unique_ptr<Tracker> tracker_;
  std::vector<core::Track> last_;
  int64_t frame_ = 0;
};

TEST(SortTracker, ReportsEverythingInTheFirstMinHitsUpdates) {
  Driver d(SortTrackerConfig());
  for (int f = 0; f < 3; ++f) {
    d.Step({Det(100, 100)});
    ASSERT_NE(d.Find(1), nullptr);
    EXPECT_TRUE(IsReported(*d.Find(1))) << "update " << f + 1;
  }
}

TEST(SortTracker, LaterTrackIsHiddenUntilThreeMatchesAfterCreation) {
  Driver d(SortTrackerConfig());
  for (int f = 0; f < 4; ++f) d.Step({});  // past the start-up window
  for (int k = 0; k < 3; ++k) {
    d.Step({Det(100, 100)});
    EXPECT_EQ(d.Find(1)->state, TrackState::kTentative) << k;
    EXPECT_FALSE(IsReported(*d.Find(1)));
  }
  d.Step({Det(100, 100)});  // creation + 3 matches
  EXPECT_TRUE(IsReported(*d.Find(1)));
  EXPECT_EQ(d.Find(1)->hits, 4);

  d.Step({});  // one miss: kept (max_age 1), not reported
  EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
  EXPECT_EQ(d.Find(1)->frames_since_update, 1);
  d.Step({Det(100, 100)});  // re-found: same id, but the streak starts again
  EXPECT_EQ(d.Find(1)->state, TrackState::kTentative);
  d.Step({Det(100, 100)});
  d.Step({Det(100, 100)});
  EXPECT_TRUE(IsReported(*d.Find(1)));
  EXPECT_EQ(d.tracker().stats().tracks_created, 1);
}

TEST(SortTracker, RemovedAfterMoreThanMaxAgeMisses) {
  Driver d(SortTrackerConfig());
  d.Step({Det(100, 100)});
  d.Step({});
  EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
  d.Step({});
  ASSERT_NE(d.Find(1), nullptr);
  EXPECT_EQ(d.Find(1)->state, TrackState::kRemoved);  // reported once as removed
  d.Step({});
  EXPECT_EQ(d.Find(1), nullptr);
  d.Step({Det(100, 100)});
  EXPECT_NE(d.Find(2), nullptr);  // a new id
}

TEST(SortTracker, BelowIouThresholdStartsANewTrack) {
  Driver d(SortTrackerConfig());
  d.Step({Det(100, 100)});
  d.Step({Det(130, 100)});  // IoU with (100,100,40,100) = 10/70 < 0.3
  EXPECT_NE(d.Find(2), nullptr);
  EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
}

TEST(DefaultTracker, FirstUpdateConfirmsLaterTracksNeedMinHits) {
  Driver d(TrackerConfig{});
  d.Step({Det(100, 100)});
  EXPECT_TRUE(IsReported(*d.Find(1)));
  d.Step({Det(100, 100), Det(400, 100)});
  EXPECT_EQ(d.Find(2)->state, TrackState::kTentative);
  d.Step({Det(100, 100), Det(400, 100)});
  EXPECT_EQ(d.Find(2)->state, TrackState::kConfirmed);  // min_hits = 1 match after creation
  EXPECT_EQ(d.NumReported(), 2);
}

TEST(DefaultTracker, UnmatchedTentativeTrackIsRemovedAtOnce) {
  Driver d(TrackerConfig{});
  d.Step({});
  d.Step({Det(100, 100)});
  EXPECT_EQ(d.Find(1)->state, TrackState::kTentative);
  d.Step({});
  EXPECT_EQ(d.Find(1)->state, TrackState::kRemoved);
  EXPECT_EQ(d.tracker().stats().tracks_removed, 1);
}

TEST(DefaultTracker, LostTrackIsReassociatedWithItsIdWithinMaxAge) {
  TrackerConfig c;
  c.max_age = 10;
  Driver d(c);
  // Walks right at 4 px / frame; 40 px wide, so after 10 frames the old box no longer overlaps.
  float x = 100;
  for (int f = 0; f < 5; ++f, x += 4) d.Step({Det(x, 100)});
  for (int f = 0; f < 10; ++f, x += 4) {
    d.Step({});
    EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
    EXPECT_FALSE(IsReported(*d.Find(1)));
  }
  EXPECT_EQ(d.Find(1)->frames_since_update, 10);
  d.Step({Det(x, 100)});
  EXPECT_EQ(d.Find(1)->state, TrackState::kConfirmed);
  EXPECT_TRUE(IsReported(*d.Find(1)));
  EXPECT_EQ(d.tracker().stats().tracks_created, 1);
}

TEST(DefaultTracker, LostTrackIsRemovedAfterMaxAge) {
  TrackerConfig c;
  c.max_age = 3;
  Driver d(c);
  d.Step({Det(100, 100)});
  for (int f = 0; f < 3; ++f) d.Step({});
  EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
  d.Step({});
  EXPECT_EQ(d.Find(1)->state, TrackState::kRemoved);
  d.Step({Det(100, 100)});
  EXPECT_NE(d.Find(2), nullptr);
}

TEST(DefaultTracker, LowScoreDetectionContinuesButNeverStartsOrRevives) {
  Driver d(TrackerConfig{});
  d.Step({Det(100, 100, 0.9f)});
  d.Step({Det(101, 100, 0.3f)});  // second pass: continues the confirmed track
  EXPECT_EQ(d.Find(1)->frames_since_update, 0);
  EXPECT_FLOAT_EQ(d.Find(1)->score, 0.3f);
  d.Step({Det(500, 100, 0.3f)});  // far away: no new track from a low-score box
  EXPECT_EQ(d.Find(2), nullptr);
  EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
  d.Step({Det(101, 100, 0.3f)});  // a lost track is not revived by a low-score box
  EXPECT_EQ(d.Find(1)->state, TrackState::kLost);
  d.Step({Det(101, 100, 0.65f)});  // high score: revives it
  EXPECT_EQ(d.Find(1)->state, TrackState::kConfirmed);
  d.Step({Det(101, 100, 0.65f), Det(500, 100, 0.65f)});  // >= high_score but < new_track_score
  EXPECT_EQ(d.Find(2), nullptr);
  d.Step({Det(101, 100, 0.05f)});  // below low_score: dropped
  EXPECT_EQ(d.tracker().stats().dropped_low_score, 1);
}

TEST(Trackers, InvalidDetectionsAndTimeAnomaliesAreCountedNotFatal) {
  for (const auto& c : {SortTrackerConfig(), TrackerConfig{}}) {
    const auto tracker = CreateTracker(c);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<core::Detection> bad = {Det(nan, 10), Det(10, 10, nan), Det(10, 10),
                                        Det(200, 10, 0.9f, ObjectClass::kPerson, -5, 10)};
    tracker->Update(bad, 0);
    const auto out = tracker->Update(bad, 0);  // same time again
    EXPECT_EQ(tracker->stats().invalid_detections, 6);
    EXPECT_EQ(tracker->stats().time_not_increasing, 1);
    ASSERT_EQ(out.size(), 1u);  // only the valid detection's track
    EXPECT_TRUE(out[0].box.Valid());
  }
}

TEST(Trackers, PredictExtrapolatesWithoutChangingTheTracker) {
  for (const auto& c : {SortTrackerConfig(), TrackerConfig{}}) {
    Driver a(c), b(c);
    for (int f = 0; f < 6; ++f) {
      a.Step({Det(100 + 5.f * f, 100)});
      b.Step({Det(100 + 5.f * f, 100)});
    }
    // Half a frame ahead: about 2.5 px further right than the last estimate.
    const auto last = a.Find(1)->box;
    const auto pred = a.tracker().Predict(6 * kFrameUs - kFrameUs / 2);
    ASSERT_EQ(pred.size(), 1u);
    EXPECT_NEAR(pred[0].box.x - last.x, 2.5, 0.6);
    EXPECT_GT(pred[0].vx_pxps, 100);  // ~5 px/frame at 25 Hz = 125 px/s
    const auto ra = a.Step({Det(130, 100)});
    const auto rb = b.Step({Det(130, 100)});
    ASSERT_EQ(ra.size(), rb.size());
    EXPECT_FLOAT_EQ(ra[0].box.x, rb[0].box.x);
  }
}

TEST(MultiClassTracker, GroupsAreIndependentAndIdsUnique) {
  MultiClassTrackerConfig c;
  c.pedestrian = At25Hz(TrackerConfig{});
  c.vehicle = At25Hz(TrackerConfig{});
  const auto mct = MultiClassTracker::Create(c);
  // A person and a car on the same box: two tracks, never matched to each other's group.
  auto out = mct->Update({Det(100, 100, 0.9f), Det(100, 100, 0.9f, ObjectClass::kCar)}, 0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NE(out[0].id, out[1].id);
  EXPECT_EQ(out[0].cls, ObjectClass::kPerson);
  EXPECT_EQ(out[1].cls, ObjectClass::kCar);
  // Car -> truck flip keeps the vehicle track; the class is the score-weighted majority.
  out = mct->Update({Det(100, 100, 0.9f), Det(100, 100, 0.5f, ObjectClass::kTruck)}, kFrameUs);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].id, 2);
  EXPECT_EQ(out[1].cls, ObjectClass::kCar);
  out = mct->Update({Det(100, 100, 0.9f, ObjectClass::kTruck)}, 2 * kFrameUs);
  EXPECT_EQ(out.back().cls, ObjectClass::kTruck);  // 1.4 truck vs 0.9 car
  EXPECT_EQ(out.back().id, 2);
  EXPECT_EQ(out.front().state, TrackState::kLost);  // the person had no detection
  EXPECT_EQ(GroupOf(ObjectClass::kCyclist), ClassGroup::kPedestrian);
  EXPECT_EQ(GroupOf(ObjectClass::kBus), ClassGroup::kVehicle);
}

// ---- Golden runs on TUD-Campus with the detections SORT was published with.

struct TudRun {
  MotMetrics sort, def;
};

const TudRun* RunTud() {
  static const TudRun* result = []() -> const TudRun* {
    const std::string dir = core::DataDir() + "/mot15/TUD-Campus";
    if (!core::FileExists(dir + "/det/det.txt")) return nullptr;
    MotReadOptions det_opts;
    det_opts.kind = MotFileKind::kDetections;
    det_opts.strict = true;
    MotReadOptions gt_opts;
    gt_opts.strict = true;
    const auto det = ReadMotFile(dir + "/det/det.txt", det_opts);
    const auto gt = ReadMotFile(dir + "/gt/gt.txt", gt_opts);
    MotRunOptions run;
    run.fps = 25;  // TUD-Campus
    auto* r = new TudRun;
    r->sort = EvaluateMot(gt.records, RunTrackerOnMot(det.records, SortTrackerConfig(), run));
    r->def = EvaluateMot(gt.records, RunTrackerOnMot(det.records, TrackerConfig{}, run));
    return r;
  }();
  return result;
}

#define SKIP_WITHOUT_TUD()                                                 \
  P2CWS_REQUIRE_SHARED(core::DataDir() + "/mot15/TUD-Campus/det/det.txt"); \
  P2CWS_REQUIRE_SHARED(core::DataDir() + "/mot15/TUD-Campus/gt/gt.txt");   \
  ASSERT_NE(RunTud(), nullptr)

TEST(TudCampus, SortReproducesItsPublishedRow) {
  SKIP_WITHOUT_TUD();
  // SORT README, TUD-Campus (MOTChallenge devkit): Rcll 68.5 Prcn 94.3 FP 15 FN 113 IDs 6
  // MOTA 62.7 MOTP 73.7 (devkit MOTP = 100 (1 - motp)).
  const MotMetrics& m = RunTud()->sort;
  EXPECT_NEAR(m.recall, 0.685, 5e-4);
  EXPECT_NEAR(m.precision, 0.943, 5e-4);
  EXPECT_EQ(m.num_false_positives, 15);
  EXPECT_EQ(m.num_misses, 113);
  EXPECT_EQ(m.num_switches, 6);
  EXPECT_NEAR(m.mota, 0.627, 5e-4);
  EXPECT_NEAR(1.0 - m.motp, 0.737, 5e-4);
}

TEST(TudCampus, DefaultTrackerBeatsSort) {
  SKIP_WITHOUT_TUD();
  const TudRun& r = *RunTud();
  EXPECT_GT(r.def.mota, r.sort.mota + 0.02);
  EXPECT_LT(r.def.num_switches, r.sort.num_switches);
  EXPECT_GT(r.def.idf1, r.sort.idf1);
  // Recorded in docs/TRACKING.md; a change here must update the doc.
  EXPECT_NEAR(r.def.mota, 0.671, 5e-4);
  EXPECT_EQ(r.def.num_switches, 2);
}

}  // namespace
}  // namespace p2cws::track
