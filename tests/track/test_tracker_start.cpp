// tentative_start_score (track/tracker.h; docs/WARNINGS.md, "Tentative pedestrians"): a person
// walking into view scores below new_track_score for a few frames; the default tracker may start
// a tentative track from those boxes, and confirms it min_hits matches after its first detection
// at new_track_score — the frame a track started by that detection would be confirmed. Measured
// on TUD-Campus: with the start at high_score every MOT metric is unchanged.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "track/mot_format.h"
#include "track/mot_metrics.h"
#include "track/mot_runner.h"
#include "track/tracker.h"

namespace p2cws::track {
namespace {

using core::TrackState;

core::Detection Person(float x, float score) {
  core::Detection d;
  d.box = {x, 100, 40, 100};
  d.score = score;
  d.cls = core::ObjectClass::kPerson;
  return d;
}

// CenterNet's gates of the pipeline: high 0.35, new 0.4, low 0.2, min_hits 1; nothing in view
// at the first update.
TrackerConfig Gates(float start) {
  TrackerConfig c;
  c.frame_rate_hz = 10;
  c.high_score = 0.35f;
  c.new_track_score = 0.4f;
  c.low_score = 0.2f;
  c.tentative_start_score = start;
  return c;
}

// Scores of one walker, frame by frame from frame 1; returns (state per frame, id per frame).
std::vector<std::pair<TrackState, int>> Walk(const TrackerConfig& c,
                                             const std::vector<float>& scores) {
  auto t = CreateTracker(c);
  t->Update({}, 0);
  std::vector<std::pair<TrackState, int>> out;
  for (size_t k = 0; k < scores.size(); ++k) {
    const auto tracks =
        t->Update({Person(100 + 3.0f * k, scores[k])}, static_cast<int64_t>(k + 1) * 100000);
    out.emplace_back(TrackState::kRemoved, -1);
    for (const auto& tr : tracks)
      if (tr.state != TrackState::kRemoved) out.back() = {tr.state, tr.id};
  }
  return out;
}

TEST(TentativeStart, TrackStartsAtTheFirstUsableBoxAndConfirmsWhenItWouldHave) {
  const std::vector<float> scores = {0.36f, 0.38f, 0.45f, 0.5f, 0.3f};
  const auto before = Walk(Gates(-1), scores);
  const auto after = Walk(Gates(0.35f), scores);
  // Before: nothing until the 0.45 box (frame 3) starts a track, confirmed at frame 4.
  EXPECT_EQ(before[0].second, -1);
  EXPECT_EQ(before[1].second, -1);
  EXPECT_EQ(before[2].first, TrackState::kTentative);
  EXPECT_EQ(before[3].first, TrackState::kConfirmed);
  // After: tentative from frame 1 (the 0.36 box), same confirmation frame, one id throughout.
  EXPECT_EQ(after[0].first, TrackState::kTentative);
  EXPECT_EQ(after[1].first, TrackState::kTentative);
  EXPECT_EQ(after[2].first, TrackState::kTentative);
  EXPECT_EQ(after[3].first, TrackState::kConfirmed);
  EXPECT_EQ(after[4].first, TrackState::kConfirmed);  // the 0.3 box continues it (low pass)
  for (const auto& a : after) EXPECT_EQ(a.second, after[0].second);
}

TEST(TentativeStart, BoxesThatNeverReachNewTrackScoreNeverConfirm) {
  const auto after = Walk(Gates(0.35f), {0.36f, 0.38f, 0.37f, 0.39f, 0.36f, 0.38f});
  for (const auto& a : after) EXPECT_EQ(a.first, TrackState::kTentative);
  // Below tentative_start_score nothing starts.
  const auto low = Walk(Gates(0.35f), {0.3f, 0.34f, 0.3f});
  for (const auto& a : low) EXPECT_EQ(a.second, -1);
}

TEST(TentativeStart, ConfigIsCheckedAgainstTheOtherGates) {
  TrackerConfig c = Gates(0.3f);  // below high_score
  EXPECT_THROW(ValidateTrackerConfig(c), core::Error);
  c = Gates(0.45f);  // above new_track_score
  try {
    ValidateTrackerConfig(c, "site.yaml: tracker");
    ADD_FAILURE();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("tracker.tentative_start_score"), std::string::npos)
        << e.what();
  }
  const TrackerConfig y =
      LoadTrackerConfig(YAML::Load("{high_score: 0.35, new_track_score: 0.4, "
                                   "tentative_start_score: 0.35}"));
  EXPECT_FLOAT_EQ(y.tentative_start_score, 0.35f);
  EXPECT_FLOAT_EQ(TrackerConfig{}.StartScore(), TrackerConfig{}.new_track_score);
}

TEST(TentativeStart, TudCampusMetricsAreUnchangedWithTheStartAtHighScore) {
  P2CWS_REQUIRE_SHARED(core::DataDir() + "/mot15/TUD-Campus/det/det.txt");
  const std::string dir = core::DataDir() + "/mot15/TUD-Campus";
  MotReadOptions det_opts;
  det_opts.kind = MotFileKind::kDetections;
  const auto det = ReadMotFile(dir + "/det/det.txt", det_opts);
  const auto gt = ReadMotFile(dir + "/gt/gt.txt", {});
  MotRunOptions run;
  run.fps = 25;
  TrackerConfig c;
  const MotMetrics base = EvaluateMot(gt.records, RunTrackerOnMot(det.records, c, run));
  c.tentative_start_score = c.high_score;  // 0.6: tracks from [0.6, 0.7) boxes too
  const MotMetrics m = EvaluateMot(gt.records, RunTrackerOnMot(det.records, c, run));
  // docs/TRACKING.md: MOTA 0.671, IDF1 0.752, 2 switches, both ways.
  EXPECT_NEAR(m.mota, 0.671, 5e-4);
  EXPECT_NEAR(m.idf1, 0.752, 5e-4);
  EXPECT_EQ(m.num_switches, 2);
  EXPECT_EQ(m.num_false_positives, base.num_false_positives);
  EXPECT_EQ(m.num_misses, base.num_misses);
  // High_score 0.5 shows the rule at work: more boxes start tracks, and MOTA is better than
  // with those boxes and the start at new_track_score (0.657 vs 0.652, measured).
  TrackerConfig low;
  low.high_score = 0.5f;
  const MotMetrics l0 = EvaluateMot(gt.records, RunTrackerOnMot(det.records, low, run));
  low.tentative_start_score = 0.5f;
  const MotMetrics l1 = EvaluateMot(gt.records, RunTrackerOnMot(det.records, low, run));
  EXPECT_NEAR(l0.mota, 0.652, 5e-4);
  EXPECT_NEAR(l1.mota, 0.657, 5e-4);
}

}  // namespace
}  // namespace p2cws::track
