// ConflictRecorder on hand-made frames: one conflict from its first event to its cancel, the
// columns against values computed by hand, the 100 ms samples, the manoeuvre, observed and
// predicted PET, and the 15-minute counts across an interval boundary.
#include <gtest/gtest.h>

#include <cmath>

#include "analytics/conflict_recorder.h"

namespace p2cws::analytics {
namespace {

constexpr int64_t kUnix0Us = 1767225600000000;  // 2026-01-01T00:00:00Z

core::WarningEvent Event(core::EventKind kind, double t_s, core::Level level) {
  core::WarningEvent e;
  e.kind = kind;
  e.conflict_id = 7;
  e.t_us = static_cast<int64_t>(std::llround(t_s * 1e6));
  e.pedestrian_id = 3;
  e.vehicle_id = 11;
  e.level = level;
  e.conflict_point_m = {0, 0};
  return e;
}

// A car drives east along y = 0 at 10 m/s, x = 10 (t - 2), and turns north at t = 2.5 s
// (x = 5, y = 10 (t - 2.5)): its centre is at the conflict point (0, 0) at t = 2.0 s. A
// pedestrian walks north along x = 0 at 1.25 m/s and is at the point at t = 2.6 s.
struct World {
  static cv::Point2d Car(double t) {
    return t <= 2.5 ? cv::Point2d(10 * (t - 2), 0) : cv::Point2d(5, 10 * (t - 2.5));
  }
  static cv::Point2d CarVelocity(double t) {
    return t <= 2.5 ? cv::Point2d(10, 0) : cv::Point2d(0, 10);
  }
  static cv::Point2d Pedestrian(double t) { return {0, 1.25 * (t - 2.6)}; }
};

core::FrameResult Frame(double t_s) {
  core::FrameResult r;
  r.t_us = static_cast<int64_t>(std::llround(t_s * 1e6));
  r.unix_us = kUnix0Us + r.t_us;
  core::PedestrianResult p;
  p.track_id = 3;
  p.ground_m = World::Pedestrian(t_s);
  r.pedestrians.push_back(p);
  core::GroundVehicle v;
  v.id = 11;
  v.position_m = World::Car(t_s);
  r.vehicles.push_back(v);
  core::Track track;
  track.id = 11;
  track.cls = core::ObjectClass::kBus;
  track.state = core::TrackState::kConfirmed;
  r.tracks.push_back(track);
  return r;
}

// Fills what the engine would put in an event at t.
void Decide(core::WarningEvent* e, double t, double ttc, double gap, std::optional<double> p) {
  e->time_to_conflict_s = ttc;
  e->min_distance_m = gap;
  e->p_cross = p;
  e->pedestrian_position_m = World::Pedestrian(t);
  e->vehicle_position_m = World::Car(t);
  e->pedestrian_velocity_mps = {0, 1.25};
  e->vehicle_velocity_mps = World::CarVelocity(t);
  e->vehicle_speed_mps = 10;
  e->pet_s = 0.9;
}

TEST(ConflictRecorder, OneConflictEveryColumnByHand) {
  RecorderConfig rc;
  rc.rsu_id = "rsu-7";
  rc.camera = "north";
  ConflictRecorder rec(rc);
  RecorderOutput out;
  core::WarningEvent last;
  // 30 fps from t = 1.0 s to 3.5 s; new at 1.0 (advisory), warning from 1.5 (crosswalk cw-1,
  // lane east), updates every 0.1 s with a falling TTC, cancel at 3.5 s.
  for (int k = 0; k <= 75; ++k) {
    const double t = 1.0 + k / 30.0;
    core::FrameResult r = Frame(t);
    const bool is_cancel = k == 75;
    if (k == 0 || (k % 3 == 0 && !is_cancel)) {
      const core::Level level = t < 1.5 - 1e-9 ? core::Level::kAdvisory
                                : t < 2.2      ? core::Level::kWarning
                                               : core::Level::kImminent;
      core::WarningEvent e =
          Event(k == 0 ? core::EventKind::kNew : core::EventKind::kUpdate, t, level);
      // TTC falls to 0.05 s at t = 2.6, then the conflict time is passed (negative: not a TTC).
      Decide(&e, t, 2.65 - t, std::max(0.0, 2.0 - t),
             k < 30 ? std::optional(0.2 + t / 10) : std::nullopt);
      if (level >= core::Level::kWarning) {
        e.crosswalk_id = "cw-1";
        e.lane_id = "east";
        e.maneuver = core::Maneuver::kLeft;  // the engine's hypothesis along its lane
        e.vehicle_speed_mps = t;             // so that the first warning's value is recognisable
      }
      r.warnings.push_back(e);
      last = e;
    }
    if (is_cancel) {
      core::WarningEvent c = last;
      c.kind = core::EventKind::kCancel;
      c.t_us = r.t_us;
      c.level = core::Level::kNone;
      r.warnings.push_back(c);
    } else {
      r.active_warnings.push_back(last);
    }
    rec.Add(r, &out);
  }
  ASSERT_EQ(out.conflicts.size(), 1u);
  const ConflictRecord& c = out.conflicts[0].record;
  EXPECT_EQ(c.rsu_id, "rsu-7");
  EXPECT_EQ(c.camera, "north");
  EXPECT_EQ(c.conflict_id, 7u);
  EXPECT_EQ(c.pedestrian_id, 3);
  EXPECT_EQ(c.vehicle_id, 11);
  EXPECT_EQ(c.vehicle_source, "camera");
  EXPECT_EQ(c.vehicle_class, "bus");
  EXPECT_EQ(c.start_unix_ms, 1767225601000);
  EXPECT_EQ(c.end_unix_ms, 1767225603500);
  EXPECT_EQ(c.max_level, core::Level::kImminent);
  EXPECT_EQ(c.crosswalk_id.value_or(""), "cw-1");
  EXPECT_EQ(c.lane_id.value_or(""), "east");
  // The first warning is the event at k = 15 (t = 1.5 s): its vehicle speed was set to t.
  ASSERT_TRUE(c.vehicle_speed_mps);
  EXPECT_NEAR(*c.vehicle_speed_mps, 1.5, 1e-9);
  EXPECT_NEAR(c.pedestrian_speed_mps.value_or(-1), 1.25, 1e-12);
  // Smallest non-negative TTC: events every 0.1 s, 2.65 - t at t = 2.6 s (k = 48).
  ASSERT_TRUE(c.min_ttc_s);
  EXPECT_NEAR(*c.min_ttc_s, 0.05, 1e-9);
  EXPECT_NEAR(c.min_distance_m.value_or(-1), 0.0, 1e-12);
  // P(crossing) only on the events before k = 30 (t < 2.0): the last, k = 27, 0.2 + 1.9 / 10.
  EXPECT_NEAR(c.p_cross_max.value_or(-1), 0.2 + 1.9 / 10, 1e-12);
  // The engine's hypothesis (its events had a lane): left; the car's heading agrees (east to
  // north, +90 degrees, counter-clockwise; TheEnginesManeuverFirstTheHeadingWithout).
  EXPECT_EQ(c.maneuver, "left");
  // Observed PET: the car's centre is at (0, 0) at t = 2.0 s, the pedestrian at t = 2.6 s; the
  // 100 ms samples are at the frames t = 1.0 + 3k/30 -> exactly 2.0 and 2.6.
  ASSERT_TRUE(c.pet_s);
  EXPECT_NEAR(*c.pet_s, 0.6, 1e-9);
  // Samples every 100 ms while issued: frames k = 0, 3, ..., 72 -> 25.
  const auto& s = out.conflicts[0].samples;
  ASSERT_EQ(s.size(), 25u);
  EXPECT_EQ(s[0].t_unix_ms, 1767225601000);
  EXPECT_EQ(s[1].t_unix_ms, 1767225601100);
  EXPECT_EQ(s.back().t_unix_ms, 1767225603400);
  EXPECT_EQ(s[0].level, core::Level::kAdvisory);
  EXPECT_EQ(s.back().level, core::Level::kImminent);
  EXPECT_NEAR(s[10].pedestrian_y_m.value_or(99), 1.25 * (2.0 - 2.6), 1e-9);  // t = 2.0 s
  EXPECT_NEAR(s[10].vehicle_x_m.value_or(99), 0, 1e-9);
  EXPECT_EQ(rec.OpenConflicts(), 0u);
  // The JSON is the row.
  const auto j = ToJson(c);
  EXPECT_EQ(j["max_level"], "imminent");
  EXPECT_EQ(j["crosswalk_id"], "cw-1");
  EXPECT_TRUE(j["clip"].is_null());
  EXPECT_EQ(j.size(), 22u);
}

// The car of World turns left (east to north) by its heading. Events that carry the engine's
// lane hypothesis decide the column whatever the heading says; without a lane the heading rule
// does. Several hypotheses over the conflict: the first one at its highest level.
TEST(ConflictRecorder, TheEnginesManeuverFirstTheHeadingWithout) {
  struct Step {
    double t;
    core::Level level;
    std::string lane;
    core::Maneuver maneuver;
  };
  auto run = [](const std::vector<Step>& steps) {
    ConflictRecorder rec(RecorderConfig{});
    RecorderOutput out;
    for (size_t k = 0; k < steps.size(); ++k) {
      const Step& st = steps[k];
      core::FrameResult r = Frame(st.t);
      core::WarningEvent e =
          Event(k == 0 ? core::EventKind::kNew : core::EventKind::kUpdate, st.t, st.level);
      Decide(&e, st.t, 2.65 - st.t, 1.0, std::nullopt);
      e.lane_id = st.lane;
      e.maneuver = st.maneuver;
      r.warnings.push_back(e);
      r.active_warnings.push_back(e);
      rec.Add(r, &out);
    }
    rec.Finish(kUnix0Us / 1000 + 4000, &out);
    EXPECT_EQ(out.conflicts.size(), 1u);
    return out.conflicts.empty() ? std::string() : out.conflicts[0].record.maneuver;
  };
  using core::Level;
  using core::Maneuver;
  const std::vector<double> ts = {1.0, 1.5, 2.0, 2.4, 2.8, 3.2};
  auto steps = [&](const std::string& lane, Maneuver m) {
    std::vector<Step> s;
    s.reserve(ts.size());
    for (double t : ts) s.push_back({t, t < 2 ? Level::kAdvisory : Level::kWarning, lane, m});
    return s;
  };
  EXPECT_EQ(run(steps("", Maneuver::kStraight)), "left");          // no lane: the heading
  EXPECT_EQ(run(steps("east", Maneuver::kRight)), "right");        // the engine's, not "left"
  EXPECT_EQ(run(steps("east", Maneuver::kStraight)), "straight");  // straight is a hypothesis
  // The advisory's hypothesis was straight, the warning's (the highest level) right, then
  // straight again at that level: the first at the highest level decides.
  std::vector<Step> mixed = steps("east", Maneuver::kStraight);
  mixed[2].maneuver = Maneuver::kRight;
  EXPECT_EQ(run(mixed), "right");
  // Only the advisories had a lane: theirs.
  std::vector<Step> early = steps("", Maneuver::kStraight);
  early[0] = {1.0, Level::kAdvisory, "east", Maneuver::kRight};
  EXPECT_EQ(run(early), "right");
}

TEST(ConflictRecorder, PredictedPetWithoutPassageStraightAndOpenAtTheEnd) {
  ConflictRecorder rec(RecorderConfig{});
  RecorderOutput out;
  for (int k = 0; k < 10; ++k) {
    const double t = k / 10.0;
    core::FrameResult r;
    r.t_us = static_cast<int64_t>(std::llround(t * 1e6));
    r.unix_us = kUnix0Us + r.t_us;
    core::WarningEvent e =
        Event(k == 0 ? core::EventKind::kNew : core::EventKind::kUpdate, t, core::Level::kWarning);
    e.conflict_point_m = {50, 50};      // nobody gets near it
    e.vehicle_velocity_mps = {8, 0.5};  // 3.6 degrees left of east: straight
    e.vehicle_speed_mps = 8;
    e.pet_s = 1.4 - k * 0.05;
    e.time_to_conflict_s = std::nan("");  // a NaN never becomes a value
    r.warnings.push_back(e);
    r.active_warnings.push_back(e);
    rec.Add(r, &out);
  }
  EXPECT_TRUE(out.conflicts.empty());
  EXPECT_EQ(rec.OpenConflicts(), 1u);
  rec.Finish(1767225605000, &out);
  ASSERT_EQ(out.conflicts.size(), 1u);
  const ConflictRecord& c = out.conflicts[0].record;
  EXPECT_EQ(c.end_unix_ms, 1767225605000);
  EXPECT_EQ(c.maneuver, "straight");
  EXPECT_NEAR(c.pet_s.value_or(-1), 1.4 - 9 * 0.05, 1e-12);  // the smallest prediction
  EXPECT_FALSE(c.min_ttc_s);
  EXPECT_FALSE(c.crosswalk_id);
  EXPECT_EQ(c.vehicle_class, "unknown");
  EXPECT_GE(rec.Stats().non_finite_values, 10);
}

TEST(ConflictRecorder, ObuAndFusedAndCamSources) {
  for (const auto& [label, fused, want] :
       {std::tuple{"obu-7", -1, "obu"}, {"obu-7", 11, "fused"}, {"its-1234", -1, "cam"}}) {
    ConflictRecorder rec(RecorderConfig{});
    RecorderOutput out;
    core::FrameResult r = Frame(1);
    r.vehicles[0].id = core::kObuIdBase;
    r.vehicles[0].from_obu = true;
    r.vehicles[0].label = label;
    r.vehicles[0].fused_track_id = fused;
    core::WarningEvent e = Event(core::EventKind::kNew, 1, core::Level::kAdvisory);
    e.vehicle_id = core::kObuIdBase;
    r.warnings.push_back(e);
    rec.Add(r, &out);
    rec.Finish(1767225602000, &out);
    ASSERT_EQ(out.conflicts.size(), 1u);
    EXPECT_EQ(out.conflicts[0].record.vehicle_source, want) << label;
    // A fused report takes the class of the camera track it replaced.
    EXPECT_EQ(out.conflicts[0].record.vehicle_class, fused >= 0 ? "bus" : "unknown") << label;
  }
}

TEST(ConflictRecorder, CountsPerFifteenMinutesAcrossTheBoundary) {
  RecorderConfig rc;
  rc.crosswalks = {{"cw-1", {{-2, -2}, {2, -2}, {2, 2}, {-2, 2}}}};
  ConflictRecorder rec(rc);
  RecorderOutput out;
  // 10 fps from 14:59:58 to 15:00:03 (the boundary at 15:00:00 = 900 s * 60 after 00:00).
  const int64_t boundary_us = kUnix0Us + int64_t{15} * 3600 * 1000000;
  for (int k = 0; k <= 50; ++k) {
    core::FrameResult r;
    r.unix_us = boundary_us - 2000000 + k * 100000;
    r.t_us = r.unix_us - kUnix0Us;
    const double t = (r.unix_us - boundary_us) * 1e-6;  // -2 .. 3 s
    // Pedestrian 1 walks across the crosswalk at 1 m/s (inside from t = -2 to 2); pedestrian 2
    // stands inside it; pedestrian 3 is outside; all seen the whole time.
    for (const auto& [id, pos] :
         {std::pair{1, cv::Point2d(0, t)}, {2, cv::Point2d(1, 1)}, {3, cv::Point2d(10, 10)}}) {
      core::PedestrianResult p;
      p.track_id = id;
      p.ground_m = pos;
      r.pedestrians.push_back(p);
    }
    // A camera car crosses the crosswalk only after the boundary, and a parked car outside.
    core::GroundVehicle v;
    v.id = 20;
    v.position_m = {-20 + 10 * t, 0};
    r.vehicles.push_back(v);
    core::Track parked;
    parked.id = 21;
    parked.cls = core::ObjectClass::kCar;
    parked.state = core::TrackState::kConfirmed;
    r.tracks.push_back(parked);
    rec.Add(r, &out);
  }
  // The first interval closed when the first frame of the next arrived.
  ASSERT_EQ(out.counts.size(), 2u);
  EXPECT_EQ(out.counts[0].bucket_unix_ms, boundary_us / 1000 - 900000);
  EXPECT_EQ(out.counts[0].crosswalk_id, "");
  EXPECT_EQ(out.counts[0].pedestrians, 3);
  EXPECT_EQ(out.counts[0].vehicles, 2);
  EXPECT_EQ(out.counts[1].crosswalk_id, "cw-1");
  EXPECT_EQ(out.counts[1].pedestrians, 2);  // 1 and 2, 20 frames inside each
  // Walking: pedestrian 1 from 0.4 s after it was first seen (speed over the last second).
  EXPECT_EQ(out.counts[1].crossings, 1);
  EXPECT_EQ(out.counts[0].crossings, 1);
  EXPECT_EQ(out.counts[1].vehicles, 0);  // before the boundary the car is at x < -20 m
  rec.Finish(boundary_us / 1000 + 3000, &out);
  ASSERT_EQ(out.counts.size(), 4u);
  EXPECT_EQ(out.counts[2].bucket_unix_ms, boundary_us / 1000);
  EXPECT_EQ(out.counts[2].pedestrians, 3);
  EXPECT_EQ(out.counts[3].pedestrians, 2);  // pedestrian 1 inside from 0 to 2 s: 21 frames
  EXPECT_EQ(out.counts[3].crossings, 1);
  EXPECT_EQ(out.counts[3].vehicles, 1);  // the car's centre is inside from t = 1.8 to 2.2 s
}

}  // namespace
}  // namespace p2cws::analytics
