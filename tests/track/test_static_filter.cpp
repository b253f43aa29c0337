// track::StaticFilter: a person track that stays within max_drift_box_h box heights of its anchor
// for min_still_s with >= min_pose_attempts pose runs and no confident pose is static; the frame
// it moves further it is a pedestrian again. Defaults (5 s, 0.1 box heights, 10 attempts); frame
// numbers at 10 fps are hand-computed.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "track/static_filter.h"

namespace p2cws::track {
namespace {

constexpr int64_t kFrameUs = 100000;  // 10 fps

core::BoxTlwhPx Box(double foot_u, double foot_v, double h = 40) {
  return {foot_u - 0.2 * h, foot_v - h, 0.4 * h, h};
}

// The first frame (0-based, from frame 0 at t = 0) at which Update returns true, -1 if none.
template <typename BoxAt>
int FirstStatic(StaticFilter* f, int frames, BoxAt box_at, bool pose_confident = false) {
  for (int n = 0; n < frames; ++n)
    if (f->Update(1, n * kFrameUs, box_at(n), true, pose_confident)) return n;
  return -1;
}

TEST(StaticFilter, StillBoxWithoutPoseIsStaticAfterMinStillS) {
  StaticFilter f;  // 5 s, 0.1 box heights, 10 attempts
  // Jitter of +-1 px on a 40 px box (0.05 box heights from the anchor): still.
  const int n = FirstStatic(&f, 200, [](int k) { return Box(100 + (k % 2 ? 1 : -1), 300, 40); });
  EXPECT_EQ(n, 50);  // t = 5.0 s after the anchor at frame 0
  EXPECT_EQ(f.stats().became_static, 1);
}

TEST(StaticFilter, AConfidentPoseKeepsItAPedestrian) {
  StaticFilter f;
  EXPECT_EQ(FirstStatic(
                &f, 300, [](int) { return Box(100, 300); }, /*pose_confident=*/true),
            -1);
  // One confident pose in the still period is enough.
  StaticFilter g;
  for (int k = 0; k < 300; ++k) {
    const bool s = g.Update(1, k * kFrameUs, Box(100, 300), true, k == 50);
    EXPECT_FALSE(s) << k;
  }
}

TEST(StaticFilter, NeverPosedIsNeverStatic) {
  StaticFilter f;
  for (int k = 0; k < 300; ++k)
    EXPECT_FALSE(f.Update(1, k * kFrameUs, Box(100, 300), false, false));
  // Nine attempts are below min_pose_attempts (10); the tenth, at frame 309, makes it static.
  for (int k = 300; k < 309; ++k)
    EXPECT_FALSE(f.Update(1, k * kFrameUs, Box(100, 300), true, false));
  EXPECT_TRUE(f.Update(1, 309 * kFrameUs, Box(100, 300), true, false));
}

TEST(StaticFilter, MovingMakesItAPedestrianAtOnceAndRestartsTheStillPeriod) {
  StaticFilter f;
  int k = 0;
  for (; k <= 50; ++k) f.Update(1, k * kFrameUs, Box(100, 300), true, false);
  ASSERT_TRUE(f.IsStatic(1));
  // 0.1 box heights (4 px on a 40 px box) is still "still" (<=), 4.5 px is not.
  EXPECT_TRUE(f.Update(1, k++ * kFrameUs, Box(104, 300), true, false));
  EXPECT_FALSE(f.Update(1, k * kFrameUs, Box(104.5, 300), true, false)) << "moved";
  EXPECT_EQ(f.stats().moved_again, 1);
  const int moved_at = k++;
  // Standing again at the new place: static once more 10 s after the move.
  int again = -1;
  for (; k < moved_at + 200; ++k)
    if (f.Update(1, k * kFrameUs, Box(104.5, 300), true, false)) {
      again = k;
      break;
    }
  EXPECT_EQ(again, moved_at + 50);
}

TEST(StaticFilter, DriftIsInBoxHeights) {
  // 6 px is 0.075 of an 80 px box (still) but 0.3 of a 20 px box (moved).
  StaticFilter big, small;
  for (int k = 0; k <= 100; ++k) {
    big.Update(1, k * kFrameUs, Box(100 + (k % 2) * 6, 300, 80), true, false);
    small.Update(1, k * kFrameUs, Box(100 + (k % 2) * 6, 300, 20), true, false);
  }
  EXPECT_TRUE(big.IsStatic(1));
  EXPECT_FALSE(small.IsStatic(1));
}

TEST(StaticFilter, BadInputIsCountedAndSkipped) {
  StaticFilter f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(f.Update(1, 0, {nan, 0, 10, 10}, true, false));
  EXPECT_FALSE(f.Update(1, 0, {0, 0, 10, 0}, true, false));
  f.Update(1, 5 * kFrameUs, Box(100, 300), true, false);
  EXPECT_FALSE(f.Update(1, 4 * kFrameUs, Box(100, 300), true, false));  // time went back
  EXPECT_EQ(f.stats().rejected, 3);
  EXPECT_FALSE(f.IsStatic(7));
  f.Forget(1);
  EXPECT_FALSE(f.IsStatic(1));
  // Ids not updated since a time are dropped; the others kept.
  for (int k = 0; k <= 50; ++k) {
    f.Update(2, k * kFrameUs, Box(100, 300), true, false);
    if (k <= 10) f.Update(3, k * kFrameUs, Box(200, 300), true, false);
  }
  ASSERT_TRUE(f.IsStatic(2));
  f.ForgetUnseenSince(20 * kFrameUs);
  EXPECT_TRUE(f.IsStatic(2));
  EXPECT_FALSE(f.Update(3, 51 * kFrameUs, Box(200, 300), true, false));  // a new anchor
}

TEST(StaticFilter, DisabledNeverStatic) {
  StaticFilterConfig c;
  c.enabled = false;
  StaticFilter f(c);
  EXPECT_EQ(FirstStatic(&f, 300, [](int) { return Box(100, 300); }), -1);
}

// Recorded from vtest.avi (tests/data/static/vtest_tracks.csv: the matched boxes of frames
// 0-299 and whether the pose stage gave a pose): the first frame and the end (exclusive, -1:
// still static at frame 299) of each static span.
std::vector<std::pair<int, int>> StaticSpans(const StaticFilterConfig& c, const std::string& object,
                                             bool ignore_poses) {
  std::ifstream in(std::string(P2CWS_SOURCE_DIR) + "/tests/data/static/vtest_tracks.csv");
  EXPECT_TRUE(in.good());
  StaticFilter f(c);
  std::vector<std::pair<int, int>> spans;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::stringstream ss(line);
    std::string cell[7];
    for (auto& x : cell) std::getline(ss, x, ',');
    if (cell[1] != object) continue;
    const int frame = std::stoi(cell[0]);
    const core::BoxTlwhPx box{std::stod(cell[2]), std::stod(cell[3]), std::stod(cell[4]),
                              std::stod(cell[5])};
    const bool pose = cell[6] == "1" && !ignore_poses;
    const bool now = f.Update(1, frame * kFrameUs, box, true, pose);
    if (now && (spans.empty() || spans.back().second >= 0)) spans.emplace_back(frame, -1);
    if (!now && !spans.empty() && spans.back().second < 0) spans.back().second = frame;
  }
  return spans;
}

TEST(StaticFilter, VtestBinIsStaticFiveSecondsAfterItsTrackStartsAndStays) {
  const auto spans = StaticSpans({}, "bin", false);
  ASSERT_EQ(spans.size(), 1u);
  EXPECT_EQ(spans[0], std::make_pair(50, -1));  // its track starts at frame 0
}

TEST(StaticFilter, VtestStandingPersonWhoWalksIsNeverStatic) {
  // It stands at about (390, 260) px from frame 30 to 150 and walks away from 151; its poses
  // are confident, and even without them its sway (0.15-0.2 box heights) keeps it moving at 0.1.
  EXPECT_TRUE(StaticSpans({}, "person", false).empty());
  EXPECT_TRUE(StaticSpans({}, "person", true).empty());
  // Without poses and with a 0.25 box-height radius it is static while it waits, 5 s after it
  // last moved that far (frame 73), and a pedestrian again at frame 155, the first frame its
  // foot point is 0.25 box heights from where it stood: "the moment it moves".
  StaticFilterConfig wide;
  wide.max_drift_box_h = 0.25;
  const auto spans = StaticSpans(wide, "person", true);
  ASSERT_EQ(spans.size(), 1u);
  EXPECT_EQ(spans[0], std::make_pair(73, 155));
}

}  // namespace
}  // namespace p2cws::track
