// Cross-camera association (src/fuse): scripted walks through two overlapping views with
// per-camera noise, where the right answer is known by construction (who is who).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "fuse/associator.h"
#include "site/site.h"

namespace p2cws::fuse {
namespace {

// Portable noise in [-a, a] (a 64-bit LCG: the same numbers on every machine).
struct Noise {
  uint64_t s = 12345;
  double Next(double a) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return a * (2.0 * static_cast<double>(s >> 11) / 9007199254740992.0 - 1.0);
  }
};

Observation Obs(const std::string& cam, int64_t track, cv::Point2d p, cv::Point2d v,
                double sigma = 0.15, core::ObjectClass cls = core::ObjectClass::kPerson) {
  Observation o;
  o.camera = cam;
  o.track_id = track;
  o.cls = cls;
  o.ground_m = p;
  o.velocity_mps = v;
  o.has_velocity = true;
  o.sigma_m = sigma;
  return o;
}

// Camera "a" sees x <= 2, camera "b" x >= -2: the overlap is 4 m wide.
std::vector<Observation> TwoViews(const cv::Point2d& p, const cv::Point2d& v, int64_t track_a,
                                  int64_t track_b, Noise* n, double noise = 0.15) {
  std::vector<Observation> o;
  if (p.x <= 2) o.push_back(Obs("a", track_a, p + cv::Point2d(n->Next(noise), n->Next(noise)), v));
  if (p.x >= -2) o.push_back(Obs("b", track_b, p + cv::Point2d(n->Next(noise), n->Next(noise)), v));
  return o;
}

TEST(Associator, OneIdForAWalkFromOneViewThroughTheOverlapIntoTheOther) {
  Associator as;
  Noise n;
  std::set<int64_t> ids;
  int fused_in_overlap = 0, steps_in_overlap = 0;
  double err_fused = 0, err_a = 0;
  for (int k = 0; k <= 114; ++k) {  // 10 Hz, x from -8 to 8 at 1.4 m/s
    const double t = 0.1 * k;
    const cv::Point2d p(-8 + 1.4 * t, 0), v(1.4, 0);
    const std::vector<Observation> obs = TwoViews(p, v, 7, 3, &n);
    const std::vector<FusedObject> f = as.Update(t, obs);
    ASSERT_EQ(f.size(), 1u) << "t " << t;
    ids.insert(f[0].id);
    if (obs.size() == 2) {
      ++steps_in_overlap;
      fused_in_overlap += f[0].members.size() == 2;
      err_fused += core::Norm(f[0].ground_m - p);
      err_a += core::Norm(obs[0].ground_m - p);
    }
  }
  EXPECT_EQ(ids.size(), 1u);
  EXPECT_EQ(steps_in_overlap, 29);  // x in [-2, 2]: 4 m / 1.4 m/s ~ 2.9 s
  EXPECT_EQ(fused_in_overlap, steps_in_overlap);
  // Two independent cameras of equal sigma: the mean error falls (by ~1/sqrt(2) on average).
  EXPECT_LT(err_fused, 0.9 * err_a);
}

TEST(Associator, TwoPeoplePassingInTheOverlapKeepTheirIds) {
  Associator as;
  Noise n;
  std::map<int, std::set<int64_t>> ids_of;  // person -> fused ids it was given
  for (int k = 0; k <= 114; ++k) {
    const double t = 0.1 * k;
    // Person 0 walks east at y = 0, person 1 west at y = 1.5: they pass at x = 0, t ~ 5.7 s.
    const cv::Point2d p0(-8 + 1.4 * t, 0), p1(8 - 1.4 * t, 1.5);
    std::vector<Observation> obs = TwoViews(p0, {1.4, 0}, 10, 20, &n);
    for (const auto& o : TwoViews(p1, {-1.4, 0}, 11, 21, &n)) obs.push_back(o);
    const std::vector<FusedObject> f = as.Update(t, obs);
    ASSERT_EQ(f.size(), 2u) << "t " << t;
    for (const FusedObject& o : f) {
      // Which person: by its members' track ids (10/20 person 0, 11/21 person 1).
      const int person = o.members[0].track_id % 2 == 0 ? 0 : 1;
      for (const Member& m : o.members) EXPECT_EQ(m.track_id % 2 == 0 ? 0 : 1, person);
      ids_of[person].insert(o.id);
    }
  }
  EXPECT_EQ(ids_of[0].size(), 1u);
  EXPECT_EQ(ids_of[1].size(), 1u);
  EXPECT_NE(*ids_of[0].begin(), *ids_of[1].begin());
}

TEST(Associator, ACamerasTrackIdSwitchKeepsTheFusedId) {
  Associator as;
  Noise n;
  std::set<int64_t> ids;
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.1 * k;
    const cv::Point2d p(-9 + 1.2 * t, 3);
    const int64_t track = t < 2.0 ? 7 : 9;  // camera a's tracker switched ids at 2 s
    const auto f = as.Update(t, {Obs("a", track, p + cv::Point2d(n.Next(0.1), 0), {1.2, 0})});
    ASSERT_EQ(f.size(), 1u);
    ids.insert(f[0].id);
  }
  EXPECT_EQ(ids.size(), 1u);
}

TEST(Associator, HiddenForASecondReappearsWithItsId) {
  Associator as;
  int64_t before = -1, after = -1;
  for (int k = 0; k <= 50; ++k) {
    const double t = 0.1 * k;
    const cv::Point2d p(-5 + 1.4 * t, 0);
    if (t > 2.0 && t < 3.0) {  // behind a bus in both views: nobody sees the person
      EXPECT_TRUE(as.Update(t, {}).empty());
      continue;
    }
    // New track ids after the occlusion (each camera's tracker lost the person).
    const auto f = as.Update(t, {Obs("a", t < 2.5 ? 1 : 5, p, {1.4, 0})});
    ASSERT_EQ(f.size(), 1u);
    (t < 2.5 ? before : after) = f[0].id;
  }
  EXPECT_EQ(before, after);
  // Beyond stale_s (2 s) the object is gone: the same place later is somebody new.
  Associator as2;
  const int64_t first = as2.Update(0, {Obs("a", 1, {0, 0}, {0, 0})}).at(0).id;
  const int64_t later = as2.Update(2.5, {Obs("a", 2, {0, 0}, {0, 0})}).at(0).id;
  EXPECT_NE(first, later);
}

TEST(Associator, AWrongJoinSplitsAfterTheConfiguredSteps) {
  AssociatorConfig cfg;
  cfg.split_after_steps = 5;
  Associator as(cfg);
  // Two people start side by side, 0.3 m apart, one seen by each camera only: joined (the
  // cameras cannot tell them apart yet). From t = 1 s person b turns north at 1.5 m/s.
  int64_t split_step = -1, first_disagree = -1;
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.1 * k;
    const cv::Point2d pa(0.0, 0.0);
    const cv::Point2d pb(0.3, t < 1.0 ? 0.0 : 1.5 * (t - 1.0));
    const cv::Point2d vb(0, t < 1.0 ? 0.0 : 1.5);
    const auto f = as.Update(t, {Obs("a", 1, pa, {0, 0}), Obs("b", 2, pb, vb)});
    if (first_disagree < 0 && core::Norm(pb - pa) > cfg.gate_sigma * std::sqrt(2 * 0.15 * 0.15))
      first_disagree = k;
    if (k == 0) {
      ASSERT_EQ(f.size(), 1u);
    }
    if (split_step < 0 && f.size() == 2) split_step = k;
  }
  // Velocities differ by 1.5 m/s from t = 1 s (the velocity gate is 1.5: not yet beyond) and
  // positions leave the gate at 0.64 m, 0.33 s later; the split comes 5 steps after that.
  ASSERT_GE(first_disagree, 0);
  EXPECT_EQ(split_step, first_disagree + cfg.split_after_steps - 1);
}

// A person camera "b" first sees at its image edge, where the cut box puts the foot point 1.5 m
// off (outside the gate): b's track starts an object of its own; once its positions agree with
// the object camera "a" holds, the two become one at once, with a's older id. Two objects that
// share a camera (that camera sees two people there) never merge.
TEST(Associator, ObjectsOfDifferentCamerasThatAgreeMergeIntoTheOlderId) {
  Associator as;
  const cv::Point2d v(1.0, 0);
  std::vector<FusedObject> f = as.Update(0.0, {Obs("a", 1, {0, 0}, v)});
  ASSERT_EQ(f.size(), 1u);
  const int64_t older = f[0].id;
  f = as.Update(0.1, {Obs("a", 1, {0.1, 0}, v), Obs("b", 5, {1.6, 0}, v)});
  ASSERT_EQ(f.size(), 2u);  // 1.5 m apart: outside the 3-sigma gate (0.64 m)
  f = as.Update(0.2, {Obs("a", 1, {0.2, 0}, v), Obs("b", 5, {1.0, 0}, v)});
  ASSERT_EQ(f.size(), 2u);  // 0.8 m: still outside
  f = as.Update(0.3, {Obs("a", 1, {0.3, 0}, v), Obs("b", 5, {0.4, 0}, v)});
  ASSERT_EQ(f.size(), 1u);  // agree: one object, the older id, both cameras
  EXPECT_EQ(f[0].id, older);
  ASSERT_EQ(f[0].members.size(), 2u);
  EXPECT_EQ(f[0].members[1].camera, "b");
  f = as.Update(0.4, {Obs("a", 1, {0.4, 0}, v), Obs("b", 5, {0.45, 0}, v)});
  ASSERT_EQ(f.size(), 1u);  // and stays one
  EXPECT_EQ(f[0].id, older);

  // Camera "a" sees two people 0.3 m apart, "b" sees only one of them: a's two objects share a
  // camera and stay two; b joins the nearer.
  Associator two;
  f = two.Update(0.0, {Obs("a", 1, {0, 0}, v), Obs("a", 2, {0, 0.3}, v)});
  ASSERT_EQ(f.size(), 2u);
  for (int k = 1; k <= 5; ++k) {
    const double t = 0.1 * k, x = 0.1 * k;
    f = two.Update(t,
                   {Obs("a", 1, {x, 0}, v), Obs("a", 2, {x, 0.3}, v), Obs("b", 9, {x, 0.02}, v)});
    ASSERT_EQ(f.size(), 2u) << "t " << t;
  }
  for (const FusedObject& o : f)
    if (o.members.size() == 2) EXPECT_EQ(o.members[0].track_id, 1);  // b is with a's track 1
}

TEST(Associator, PersonsAndVehiclesNeverMix) {
  Associator as;
  const auto f = as.Update(0, {Obs("a", 1, {0, 0}, {0, 0}),
                               Obs("b", 2, {0.1, 0}, {0, 0}, 0.15, core::ObjectClass::kCar)});
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].members.size(), 1u);
  EXPECT_TRUE(SameGroup(core::ObjectClass::kCar, core::ObjectClass::kTruck));
  EXPECT_FALSE(SameGroup(core::ObjectClass::kPerson, core::ObjectClass::kCyclist));
}

TEST(GroundSigma, IsThePixelSigmaTimesTheLargestMetresPerPixel) {
  // u -> x at 0.1 m/px, v -> y at -0.3 m/px (affine): 2 px of sigma is 0.6 m along y.
  const site::GroundPlane g = site::FitGroundPlane(
      {{{0, 100}, {0, 0}}, {{100, 100}, {10, 0}}, {{100, 0}, {10, 30}}, {{0, 0}, {0, 30}}}, "test");
  EXPECT_NEAR(GroundSigmaM(g, {50, 50}, 2.0), 0.6, 1e-9);
  // vtest's camera: a pixel near the top of the image (far) is many times a near one.
  const site::Site vtest = site::LoadSite(std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml");
  const double near = GroundSigmaM(*vtest.ground, {400, 540}, 1.0);
  const double far = GroundSigmaM(*vtest.ground, {400, 120}, 1.0);
  EXPECT_GT(far, 3 * near);
  EXPECT_GT(near, 0.005);
  EXPECT_LT(near, 0.05);
}

}  // namespace
}  // namespace p2cws::fuse
