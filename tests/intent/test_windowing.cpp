// The reference evaluation protocol: hand-worked windows on a small track, and the counts the
// issue gives for the released validation split.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "features/pcnc_csv.h"
#include "intent/dataset.h"
#include "intent/metrics.h"
#include "intent/windowing.h"

namespace p2cws::intent {
namespace {

// (frame, crossing) rows of the hand-worked track; see the comments of HandTrack* tests.
features::PcncTrack HandTrack() {
  const std::vector<std::pair<int, int>> rows = {
      {0, 0},  {2, 0},  {4, 0},  {6, 0},  {8, 0},  {10, 0}, {11, 1}, {13, 1}, {16, 1}, {20, 0},
      {24, 0}, {30, 1}, {31, 0}, {32, 0}, {40, 0}, {41, 1}, {43, 1}, {50, 1}, {51, 1}, {55, 1}};
  features::PcncTrack t{"hand.csv", "1", "1", {}};
  for (auto [f, c] : rows) {
    features::PcncRow r;
    r.frame = f;
    r.values.fill(0.f);
    r.values[features::kColPSpeed] = static_cast<float>(f);  // lets a test see which rows
    r.crossing = c;
    t.rows.push_back(r);
  }
  return t;
}

// c = 0.2 s: context frames < f0 + 6 + 3, T = floor(15 * 0.2) = 3 rows.
// h = 0.2 s: target f0 + 12, search [f0 + 9, f0 + 15); h = 0.4 s: target f0 + 18, [f0 + 15, f0 +
// 21).
WindowProtocol HandProtocol(std::vector<double> horizons) {
  WindowProtocol p;
  p.context_s = 0.2;
  p.horizons_s = std::move(horizons);
  return p;
}

TEST(Windowing, HandTrackTwoHorizons) {
  const auto w =
      MakeTrackWindows(HandTrack(), 0, HandProtocol({0.2, 0.4}), WindowStride::kReference);
  // Window 1: f0 = 0, context frames 0..8 (rows 0-4), last 3 = rows 2,3,4; first past = row 5.
  //   h 0.2: target 12 -> frames 10, 11, 13 in [9, 15); 11 and 13 tie at 1 -> earlier, row 6 (1).
  //   h 0.4: target 18 -> 16 and 20 tie at 2 -> row 8 (1).
  // Window 2 starts after row 5: f0 = 11, context 11, 13, 16 (rows 6-8), first past row 9 (20).
  //   h 0.2: target 23 -> 20 (d 3), 24 (d 1) -> row 10 (0). h 0.4: target 29 -> 30 (row 11, 1).
  // Window 3 would start at row 10 (f0 24): context rows 10-13, but no row in [33, 39): none.
  // Row 15 (f0 41): only 2 context rows (41, 43) < T: none. Row 18 (f0 51): track ends: none.
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].rows, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(w[0].label_rows, (std::vector<int>{6, 8}));
  EXPECT_EQ(w[0].labels, (std::vector<int>{1, 1}));
  EXPECT_EQ(w[0].last_state, 0);
  EXPECT_EQ(w[1].rows, (std::vector<int>{6, 7, 8}));
  EXPECT_EQ(w[1].label_rows, (std::vector<int>{10, 11}));
  EXPECT_EQ(w[1].labels, (std::vector<int>{0, 1}));
  EXPECT_EQ(w[1].last_state, 1);
}

TEST(Windowing, HandTrackSingleHorizonAndDense) {
  // Only h = 0.4: window 3 (f0 24, rows 11-13) now has a label: target 42 -> 40, 41, 43 in
  // [39, 45); 41 and 43 tie at 1 -> row 15 (1).
  const auto w = MakeTrackWindows(HandTrack(), 3, HandProtocol({0.4}), WindowStride::kReference);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[2].rows, (std::vector<int>{11, 12, 13}));
  EXPECT_EQ(w[2].label_rows, (std::vector<int>{15}));
  EXPECT_EQ(w[2].last_state, 0);
  EXPECT_EQ(w[2].track, 3);
  // Dense: a window may start at every row. Row 1 (f0 2): context 2..10 (rows 1-5) -> rows
  // 3,4,5; h 0.4 target 20 -> [17, 23): 20 (row 9, 0).
  const auto d = MakeTrackWindows(HandTrack(), 0, HandProtocol({0.4}), WindowStride::kDense);
  ASSERT_GE(d.size(), 2u);
  EXPECT_EQ(d[0].rows, w[0].rows);
  EXPECT_EQ(d[1].rows, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(d[1].label_rows, (std::vector<int>{9}));
  EXPECT_EQ(d[1].labels, (std::vector<int>{0}));
}

TEST(Windowing, WindowSetGathersContextRowsInOrder) {
  const WindowSet s = BuildWindowSet({HandTrack()}, HandProtocol({0.2, 0.4}),
                                     WindowStride::kReference, features::FeatureConfig{});
  ASSERT_EQ(s.size(), 2);
  EXPECT_EQ(s.T, 3);
  EXPECT_EQ(s.D, 51);
  // p_speed carries the frame number: window 2 holds frames 11, 13, 16; state column last.
  EXPECT_FLOAT_EQ(s.Row(1)[0 * s.D + features::kColPSpeed], 11.f);
  EXPECT_FLOAT_EQ(s.Row(1)[2 * s.D + features::kColPSpeed], 16.f);
  EXPECT_FLOAT_EQ(s.Row(1)[2 * s.D + 50], 1.f);
  EXPECT_TRUE(s.IsTransition(0, 0));
  EXPECT_TRUE(s.IsTransition(1, 0));
  EXPECT_FALSE(s.IsTransition(1, 1));
}

TEST(Windowing, RequestLongerThanEveryTrackIsAClearError) {
  WindowProtocol p;
  p.context_s = 3.0;
  p.horizons_s = {2.0};
  try {
    MakeWindows({HandTrack()}, p, WindowStride::kReference);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no window"), std::string::npos) << msg;
    EXPECT_NE(msg.find("148 frames"), std::string::npos) << msg;  // 30 * 5 - 3 + 1
    EXPECT_NE(msg.find("hand.csv with 56 frames"), std::string::npos) << msg;
  }
  WindowProtocol bad;
  bad.horizons_s = {};
  EXPECT_THROW(bad.Validate(), core::Error);
  bad.horizons_s = {1.0};
  bad.context_s = 0.05;  // floor(15 * 0.05) = 0 rows
  EXPECT_THROW(bad.Validate(), core::Error);
}

// The check: on val with c = 0.5 the protocol gives 70 windows at h = 1.5 s (copying the
// last observed state is right in 67) and 80 at h = 0.5 s.
TEST(Windowing, ValidationSplitCounts) {
  const std::string dir = core::DataDir() + "/pcnc/val";
  P2CWS_REQUIRE_SHARED(dir);
  const auto tracks = features::ReadPcncDir(dir);
  WindowProtocol p;
  p.context_s = 0.5;
  p.horizons_s = {1.5};
  const WindowSet s15 = BuildWindowSet(tracks, p, WindowStride::kReference, {});
  EXPECT_EQ(s15.T, 7);
  EXPECT_EQ(s15.size(), 70);
  std::vector<float> copy(s15.size());
  for (int w = 0; w < s15.size(); ++w) copy[w] = static_cast<float>(s15.last_state[w]);
  const auto m = Evaluate(s15, copy);
  EXPECT_EQ(m[0].copy_state.Correct(), 67);
  EXPECT_EQ(m[0].model.Correct(), 67);  // the same predictions through the model path
  EXPECT_EQ(m[0].transition_windows(), 3);
  EXPECT_EQ(m[0].majority.Correct(), 44);  // 26 of 70 windows are crossing
  p.horizons_s = {0.5};
  EXPECT_EQ(BuildWindowSet(tracks, p, WindowStride::kReference, {}).size(), 80);
}

TEST(Metrics, DecisionRules) {
  // Without state: crossing iff P(crossing) > t.
  EXPECT_EQ(Decide(0.6f, 0, 0.5f, false), 1);
  EXPECT_EQ(Decide(0.6f, 1, 0.65f, false), 0);
  // With state: flip iff P(label != state) > t; t = 0.5 is the argmax.
  EXPECT_EQ(Decide(0.6f, 0, 0.5f, true), 1);
  EXPECT_EQ(Decide(0.6f, 0, 0.65f, true), 0);  // not sure enough to flip 0 -> 1
  EXPECT_EQ(Decide(0.3f, 1, 0.65f, true), 0);  // P(flip) 0.7 > 0.65: 1 -> 0
  EXPECT_EQ(Decide(0.4f, 1, 0.65f, true), 1);  // P(flip) 0.6: keeps the state
  for (float p : {0.1f, 0.49f, 0.51f, 0.9f})
    for (int s : {0, 1}) EXPECT_EQ(Decide(p, s, 0.5f, true), Decide(p, s, 0.5f, false));
}

TEST(Metrics, PaperDefinitions) {
  Confusion c;
  c.tp = 3;
  c.tn = 5;
  c.fp = 1;
  c.fn = 1;
  EXPECT_DOUBLE_EQ(c.Accuracy(), 0.8);
  EXPECT_DOUBLE_EQ(c.F1(), 6.0 / 8.0);
  EXPECT_EQ(HorizonKey(1.5), "1.5");
  EXPECT_EQ(HorizonKey(2.0), "2");
}

}  // namespace
}  // namespace p2cws::intent
