// The `pcnc` feature mode against values computed by hand (Python float64, the reference's own
// arithmetic) from the formulas in features/pcnc_features.h, quirks included: the entrance
// "centre" p1 + p2, click order in e_angle, zeros on a track's first row, NaN angles, a gap of
// two frames, 3x3 heel sampling with ties and samples outside the image.
#include <gtest/gtest.h>

#include <cmath>

#include "features/pcnc_features.h"

namespace p2cws::features {
namespace {

// 1920x1080 like PCNC; one entrance p1 (100, 500), p2 (300, 500); road (ADE20K 6) below
// y = 600, sidewalk (the default, 11) above.
site::Site TestSite() {
  site::Site s;
  s.width_px = 1920;
  s.height_px = 1080;
  site::Crosswalk cw;
  cw.id = "cw";
  cw.entrances.push_back({{100, 500}, {300, 500}});
  s.crosswalks.push_back(cw);
  s.regions.push_back({"road", 6, {{0, 600}, {1920, 600}, {1920, 1080}, {0, 1080}}});
  s.label_map = site::RenderLabelMap(s);
  return s;
}

PcncFrame Frame(int64_t f) {
  PcncFrame fr;
  fr.frame = f;
  fr.fps = 30;
  return fr;
}

TEST(PcncFeatures, HandComputedTrackWithGapVehicleAndGroup) {
  const site::Site site = TestSite();
  PcncExtractor ex(site);
  std::vector<PcncScalars> out;
  // Frame 10: pedestrian 1 box (390, 900, 40, 100) -> c (410, 950); vehicle 5 (800, 850, 200,
  // 150) -> c (900, 925). First rows: speed 0, d = 0, so both angles NaN.
  PcncFrame f10 = Frame(10);
  f10.pedestrians = {{1, {390, 900, 40, 100}, {}}};
  f10.vehicles = {{5, {800, 850, 200, 150}}};
  ex.Process(f10, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].p_speed, 0.0);
  EXPECT_TRUE(std::isnan(out[0].v_angle));
  EXPECT_TRUE(std::isnan(out[0].e_angle));
  EXPECT_EQ(out[0].v_speed, 0.0);                         // the vehicle's first row too
  EXPECT_NEAR(out[0].v_dist, 0.4790472655767794, 1e-15);  // exp(-490.637 * 1.5 / 1000)
  // |c - (p1 + p2)| = |(410, 950) - (400, 1000)| = 50.99; exp(-50.99 * 1.7 / 1000)
  EXPECT_NEAR(out[0].e_dist, 0.9169674241486756, 1e-15);
  EXPECT_EQ(out[0].n_group, 0);
  EXPECT_EQ(out[0].e_loc, 6);  // box bottom corners (390, 1000), (430, 1000) on the road
  EXPECT_EQ(out[0].vehicle_id, 5);

  // Frame 11: pedestrian 1 moves d = (3, 4): speed = 5 * 2 * 30 * 1.7 / (200 * 1 * 5) = 0.51;
  // vehicle d = (-20, 0): speed = 20 * 60 * 1.5 / (300 * 10) = 0.6. A second pedestrian at
  // c (470, 950): |dc| * 1.7 / 100 = 0.97 < 5 -> a group of 1 each.
  PcncFrame f11 = Frame(11);
  f11.pedestrians = {{1, {393, 904, 40, 100}, {}}, {2, {450, 900, 40, 100}, {}}};
  f11.vehicles = {{5, {780, 850, 200, 150}}};
  ex.Process(f11, &out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].p_speed, 0.51, 1e-15);
  EXPECT_NEAR(out[0].v_speed, 0.6, 1e-15);
  // 1 - cos((3, 4), (-20, 0)) = 1 + 0.6; e_angle with p1 - p2 = (-200, 0): the same 1.6.
  EXPECT_NEAR(out[0].v_angle, 1.6, 1e-15);
  EXPECT_NEAR(out[0].e_angle, 1.6, 1e-15);
  EXPECT_NEAR(out[0].v_dist, 0.49566779598601757, 1e-15);
  EXPECT_NEAR(out[0].e_dist, 0.92195132916934652, 1e-15);
  EXPECT_EQ(out[0].n_group, 1);
  EXPECT_EQ(out[1].n_group, 1);
  EXPECT_EQ(out[1].p_speed, 0.0);  // pedestrian 2's first row
  EXPECT_TRUE(std::isnan(out[1].v_angle));
  EXPECT_NEAR(out[1].v_dist, 0.54002371055303033, 1e-15);
  EXPECT_NEAR(out[1].e_dist, 0.86395073667603528, 1e-15);

  // Frame 13 (frame 12 missing: a gap of 2): d = (6, 9), h 110 after 100:
  // speed = sqrt(117) * 60 * 1.7 / (210 * 2 * 5) = 0.52538...; pedestrian 2 has left.
  PcncFrame f13 = Frame(13);
  f13.pedestrians = {{1, {399, 908, 40, 110}, {}}};
  f13.vehicles = {{5, {740, 850, 200, 150}}};
  ex.Process(f13, &out);
  EXPECT_NEAR(out[0].p_speed, 0.52538032871046703, 1e-15);
  EXPECT_NEAR(out[0].v_speed, 0.6, 1e-15);  // 40 px over 2 frames: the gap divides
  EXPECT_NEAR(out[0].v_angle, 1.5547001962252289, 1e-15);
  EXPECT_NEAR(out[0].v_dist, 0.56190372421074375, 1e-15);
  EXPECT_NEAR(out[0].e_dist, 0.9377419202577616, 1e-15);
  EXPECT_EQ(out[0].n_group, 0);
}

TEST(PcncFeatures, EntranceSumNotMidpointAndClickOrder) {
  site::Site site = TestSite();
  PcncExtractor ex(site);
  std::vector<PcncScalars> out;
  // A pedestrian standing on the midpoint (200, 500) of the entrance: the reference measures to
  // p1 + p2 = (400, 1000), |(200, 500) - (400, 1000)| = 538.5 px, so e_dist = exp(-538.5 *
  // 1.7 / (10 h)), not 1.
  PcncFrame f = Frame(0);
  f.pedestrians = {{1, {180, 450, 40, 100}, {}}};
  ex.Process(f, &out);
  EXPECT_NEAR(out[0].e_dist, std::exp(-std::hypot(200.0, 500.0) * 1.7 / 1000.0), 1e-15);
  // Moving right (d = (10, 0)): 1 - cos with p1 - p2 = (-200, 0) is 2; clicked the other way
  // round (p1 = (300, 500), p2 = (100, 500)) it is 0.
  f.frame = 1;
  f.pedestrians = {{1, {190, 450, 40, 100}, {}}};
  ex.Process(f, &out);
  EXPECT_NEAR(out[0].e_angle, 2.0, 1e-15);
  std::swap(site.crosswalks[0].entrances[0].p1_px, site.crosswalks[0].entrances[0].p2_px);
  PcncExtractor ex2(site);
  f.frame = 0;
  f.pedestrians = {{1, {180, 450, 40, 100}, {}}};
  ex2.Process(f, &out);
  f.frame = 1;
  f.pedestrians = {{1, {190, 450, 40, 100}, {}}};
  ex2.Process(f, &out);
  EXPECT_NEAR(out[0].e_angle, 0.0, 1e-15);
}

TEST(PcncFeatures, NoVehicleNoCrosswalkGiveZeros) {
  site::Site site = TestSite();
  site.crosswalks.clear();
  PcncExtractor ex(site);
  std::vector<PcncScalars> out;
  PcncFrame f = Frame(0);
  f.pedestrians = {{1, {390, 900, 40, 100}, {}}};
  ex.Process(f, &out);
  f.frame = 1;
  f.pedestrians = {{1, {395, 900, 40, 100}, {}}};
  ex.Process(f, &out);
  EXPECT_EQ(out[0].v_dist, 0.0);
  EXPECT_EQ(out[0].v_angle, 0.0);  // no vehicle: 0, not NaN
  EXPECT_EQ(out[0].v_speed, 0.0);
  EXPECT_EQ(out[0].e_dist, 0.0);
  EXPECT_EQ(out[0].e_angle, 0.0);
  EXPECT_EQ(out[0].vehicle_id, -1);
}

TEST(PcncFeatures, SlowVehicleSpeedIsZeroedBelowThreshold) {
  const site::Site site = TestSite();
  PcncExtractor ex(site);
  std::vector<PcncScalars> out;
  PcncFrame f = Frame(0);
  f.pedestrians = {{1, {390, 900, 40, 100}, {}}};
  f.vehicles = {{5, {800, 850, 200, 150}}};
  ex.Process(f, &out);
  // 1 px in a frame: 1 * 60 * 1.5 / (300 * 10) = 0.03 < 0.05 -> 0.
  f.frame = 1;
  f.vehicles = {{5, {801, 850, 200, 150}}};
  ex.Process(f, &out);
  EXPECT_EQ(out[0].v_speed, 0.0);
  // 2 px: 0.06 >= 0.05 -> kept.
  f.frame = 2;
  f.vehicles = {{5, {803, 850, 200, 150}}};
  ex.Process(f, &out);
  EXPECT_NEAR(out[0].v_speed, 0.06, 1e-15);
}

TEST(PcncFeatures, HeelSamplingMajorityTiesAndOutside) {
  const site::Site site = TestSite();
  // Pixel rows 598, 599 are sidewalk, 600 road (pixel centres 599.5 / 600.5 against y = 600):
  // a heel at y 599.5 samples rows 598-600: 6 x 11, 3 x 6.
  EXPECT_EQ(PcncLocation(site, {{500, 599.5}}), 11);
  EXPECT_EQ(PcncLocation(site, {{500, 600.2}}), 6);  // rows 599-601: 3 x 11, 6 x 6
  // One heel on the road, one on the sidewalk: 9 votes each, the smaller index (6) wins.
  EXPECT_EQ(PcncLocation(site, {{500, 700}, {500, 300}}), 6);
  // Outside the image: no sample -> -1; one heel outside, one inside: the inside one decides.
  EXPECT_EQ(PcncLocation(site, {{-5, -5}, {3000, 20}}), -1);
  EXPECT_EQ(PcncLocation(site, {{-5, -5}, {500, 300}}), 11);
  // A heel in the corner pixel (0, 0): 4 of its 9 samples are inside.
  EXPECT_EQ(PcncLocation(site, {{0.5, 0.5}}), 11);
}

TEST(PcncFeatures, ForgetRestartsTheTrack) {
  const site::Site site = TestSite();
  PcncExtractor ex(site);
  std::vector<PcncScalars> out;
  PcncFrame f = Frame(0);
  f.pedestrians = {{1, {390, 900, 40, 100}, {}}};
  ex.Process(f, &out);
  EXPECT_EQ(ex.TrackedIds(), 1u);
  ex.Forget(1);
  EXPECT_EQ(ex.TrackedIds(), 0u);
  f.frame = 1;
  f.pedestrians = {{1, {395, 900, 40, 100}, {}}};
  ex.Process(f, &out);
  EXPECT_EQ(out[0].p_speed, 0.0);  // a first row again
}

}  // namespace
}  // namespace p2cws::features
