// MOT metrics against py-motmetrics: its README's worked example (hand-checkable) and its
// published TUD-Campus numbers (test_motchallenge_files, listed in shared/data/SOURCES.md).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "track/mot_format.h"
#include "track/mot_metrics.h"

namespace p2cws::track {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kNoLimit = std::numeric_limits<double>::infinity();

// py-motmetrics README: objects 1, 2 and hypotheses 1, 2, 3 over three frames.
void FeedReadmeExample(MotAccumulator* acc, int frames) {
  acc->Update(0, {1, 2}, {1, 2, 3}, {0.1, kNaN, 0.3, 0.5, 0.2, 0.3});
  if (frames > 1) acc->Update(1, {1, 2}, {1}, {0.2, 0.4});
  if (frames > 2) acc->Update(2, {1, 2}, {1, 3}, {0.6, 0.2, 0.1, 0.6});
}

TEST(MotMetrics, ReadmeExampleEvents) {
  MotAccumulator acc(kNoLimit);
  FeedReadmeExample(&acc, 3);
  const auto& ev = acc.events();
  ASSERT_EQ(ev.size(), 7u);
  // Frame 2: object 1 keeps hypothesis 1 (distance 0.6) although (1, 3) would be cheaper, and
  // object 2, last matched to hypothesis 2, now gets 3: a switch.
  EXPECT_EQ(ev[5].type, MotEventType::kMatch);
  EXPECT_EQ(ev[5].object_id, 1);
  EXPECT_EQ(ev[5].hypothesis_id, 1);
  EXPECT_DOUBLE_EQ(ev[5].distance, 0.6);
  EXPECT_EQ(ev[6].type, MotEventType::kSwitch);
  EXPECT_EQ(ev[6].object_id, 2);
  EXPECT_EQ(ev[6].hypothesis_id, 3);
}

TEST(MotMetrics, ReadmeExampleSummary) {
  MotAccumulator full(kNoLimit);
  FeedReadmeExample(&full, 3);
  const MotMetrics m = full.Compute();
  EXPECT_EQ(m.num_frames, 3);
  EXPECT_EQ(m.num_unique_objects, 2);
  EXPECT_EQ(m.mostly_tracked, 1);
  EXPECT_EQ(m.partially_tracked, 1);
  EXPECT_EQ(m.mostly_lost, 0);
  EXPECT_EQ(m.num_false_positives, 1);
  EXPECT_EQ(m.num_misses, 1);
  EXPECT_EQ(m.num_switches, 1);
  EXPECT_EQ(m.num_fragmentations, 1);
  EXPECT_NEAR(m.mota, 0.5, 1e-12);
  EXPECT_NEAR(m.motp, 0.34, 1e-12);
  EXPECT_NEAR(m.recall, 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(m.precision, 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(m.idf1, 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(m.idp, 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(m.idr, 5.0 / 6.0, 1e-12);

  MotAccumulator part(kNoLimit);  // frames 0..1: the README's "part" row
  FeedReadmeExample(&part, 2);
  const MotMetrics p = part.Compute();
  EXPECT_EQ(p.num_switches, 0);
  EXPECT_EQ(p.num_fragmentations, 0);
  EXPECT_NEAR(p.mota, 0.5, 1e-12);
  EXPECT_NEAR(p.motp, 0.5 / 3.0, 1e-12);
  EXPECT_NEAR(p.idf1, 0.75, 1e-12);
}

TEST(MotMetrics, ThresholdTurnsFarPairsIntoMissAndFalsePositive) {
  MotAccumulator acc(0.5);
  acc.Update(1, {1}, {9}, {0.51});
  const MotMetrics m = acc.Compute();
  EXPECT_EQ(m.num_misses, 1);
  EXPECT_EQ(m.num_false_positives, 1);
  EXPECT_NEAR(m.mota, -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(m.motp));
  EXPECT_EQ(m.idtp, 0);
}

TEST(MotMetrics, RejectsFramesThatDoNotIncrease) {
  MotAccumulator acc;
  acc.Update(5, {}, {}, {});
  EXPECT_THROW(acc.Update(5, {}, {}, {}), core::Error);
  EXPECT_THROW(acc.Update(6, {1}, {1}, {}), core::Error);  // wrong matrix size
}

TEST(MotMetrics, BoxesUseOneMinusIou) {
  MotAccumulator acc(0.5);
  // IoU of (0,0,10,10) and (5,0,10,10) = 50 / 150 = 1/3 -> distance 2/3 > 0.5: no match.
  // IoU of (0,0,10,10) and (0,0,10,8) = 0.8 -> distance 0.2.
  acc.UpdateBoxes(1, {1, 2}, {{0, 0, 10, 10}, {100, 0, 10, 10}}, {7, 8},
                  {{5, 0, 10, 10}, {100, 0, 10, 8}});
  const MotMetrics m = acc.Compute();
  EXPECT_EQ(m.num_matches, 1);
  EXPECT_EQ(m.num_misses, 1);
  EXPECT_EQ(m.num_false_positives, 1);
  EXPECT_NEAR(m.motp, 0.2, 1e-6);
}

TEST(MotMetrics, ReproducesPyMotmetricsOnTudCampus) {
  const std::string dir = core::DataDir() + "/mot15/TUD-Campus";
  P2CWS_REQUIRE_SHARED(dir + "/gt/gt.txt");
  P2CWS_REQUIRE_SHARED(dir + "/reference-tracker/test.txt");
  MotReadOptions opts;
  opts.strict = true;  // both files are clean: any skipped line would be a reader bug
  const auto gt = ReadMotFile(dir + "/gt/gt.txt", opts);
  const auto pred = ReadMotFile(dir + "/reference-tracker/test.txt", opts);
  const MotMetrics m = EvaluateMot(gt.records, pred.records, 0.5);
  // py-motmetrics test_motchallenge_files, TUD-Campus row.
  EXPECT_NEAR(m.idf1, 0.557659, 1e-3);
  EXPECT_NEAR(m.idp, 0.729730, 1e-3);
  EXPECT_NEAR(m.idr, 0.451253, 1e-3);
  EXPECT_NEAR(m.recall, 0.582173, 1e-3);
  EXPECT_NEAR(m.precision, 0.941441, 1e-3);
  EXPECT_EQ(m.num_unique_objects, 8);
  EXPECT_EQ(m.mostly_tracked, 1);
  EXPECT_EQ(m.partially_tracked, 6);
  EXPECT_EQ(m.mostly_lost, 1);
  EXPECT_EQ(m.num_false_positives, 13);
  EXPECT_EQ(m.num_misses, 150);
  EXPECT_EQ(m.num_switches, 7);
  EXPECT_EQ(m.num_fragmentations, 7);
  EXPECT_NEAR(m.mota, 0.526462, 1e-3);
  EXPECT_NEAR(m.motp, 0.277201, 1e-3);
}

}  // namespace
}  // namespace p2cws::track
