// The engine's decisions over time (warn/engine.h): conflict ids, re-issue, cancel, hysteresis
// against noise and glitches, intention-based starts, OBU fusion, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "core/error.h"
#include "warn/engine.h"
#include "warn/scenario_bench.h"

namespace p2cws::warn {
namespace {

// The main site of tests/scenarios: two-lane east-west road, crosswalk cw1 at x in [-2, 2].
SiteGeometry MainSite() {
  SiteGeometry s;
  s.crosswalks.push_back({"cw1", {{-2, -3.5}, {2, -3.5}, {2, 3.5}, {-2, 3.5}}});
  s.roads.push_back({"main", {{-200, -3.5}, {80, -3.5}, {80, 3.5}, {-200, 3.5}}});
  s.lanes.push_back({"eastbound", {{-200, -1.75}, {80, -1.75}}, 3.5});
  s.lanes.push_back({"westbound", {{80, 1.75}, {-200, 1.75}}, 3.5});
  return s;
}

int64_t Us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

constexpr double kV50 = 50 / 3.6;

// CPNA-25 at 50 km/h: the car's front reaches x = 0 at t = 8 s when the pedestrian (1.389 m/s
// north) is at y = -2.2; the pedestrian is seen from t = 2 s.
struct Cpna {
  double noise_m = 0;
  uint64_t seed = 7;
  std::function<void(double t, PedestrianObservation*)> ped_hook;  // edit / drop (id = -1)
  std::function<bool(double t)> car_visible = [](double) { return true; };
};

std::vector<WarningEvent> RunCpna(WarningEngine& engine, const Cpna& s, double t_end = 10) {
  GaussianNoise noise(s.seed);
  std::vector<WarningEvent> all;
  const double vp = 5 / 3.6;
  for (int k = 0; k / 15.0 <= t_end + 1e-9; ++k) {
    const double t = k / 15.0;
    TickInput tick;
    tick.t_us = Us(t);
    if (t >= 2 - 1e-9) {
      PedestrianObservation p;
      p.id = 1;
      p.t_us = tick.t_us;
      p.position_m = {0, -2.2 + vp * (t - 8)};
      p.sigma_m = s.noise_m;
      if (s.noise_m > 0) p.position_m += s.noise_m * noise.NextPoint();
      if (s.ped_hook) s.ped_hook(t, &p);
      if (p.id >= 0) tick.pedestrians.push_back(p);
    }
    if (s.car_visible(t)) {
      VehicleObservation v;
      v.id = 7;
      v.t_us = tick.t_us;
      v.position_m = {-2.25 - kV50 * (8 - t), -1.75};
      v.sigma_m = s.noise_m;
      if (s.noise_m > 0) v.position_m += s.noise_m * noise.NextPoint();
      tick.vehicles.push_back(v);
    }
    for (const auto& e : engine.Process(tick)) all.push_back(e);
  }
  return all;
}

double FirstAt(const std::vector<WarningEvent>& ev, Level level) {
  for (const auto& e : ev) {
    if (e.kind != EventKind::kCancel && e.level >= level) return e.t_us * 1e-6;
  }
  return -1;
}

TEST(WarningEngine, OneStableIdReissuedAtTenHertzThenCancelled) {
  WarningEngine engine(MainSite());
  const auto ev = RunCpna(engine, {});
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.front().kind, EventKind::kNew);
  EXPECT_EQ(ev.back().kind, EventKind::kCancel);
  EXPECT_EQ(ev.back().reason, "cleared");
  int news = 0, cancels = 0, updates_3_to_5 = 0;
  for (const auto& e : ev) {
    EXPECT_EQ(e.conflict_id, ev.front().conflict_id);
    EXPECT_EQ(e.pedestrian_id, 1);
    EXPECT_EQ(e.vehicle_id, 7);
    news += e.kind == EventKind::kNew;
    cancels += e.kind == EventKind::kCancel;
    if (e.kind == EventKind::kUpdate && e.t_us >= Us(3) && e.t_us < Us(5)) ++updates_3_to_5;
  }
  EXPECT_EQ(news, 1);
  EXPECT_EQ(cancels, 1);
  // 10 Hz re-issue from 15 Hz ticks: exactly 20 in 2 s (the schedule advances by 100 ms; the
  // level changes at 4.2 s add an immediate update but move the schedule, so 20 or 21).
  EXPECT_GE(updates_3_to_5, 20);
  EXPECT_LE(updates_3_to_5, 21);

  // Level sequence advisory -> warning -> imminent, at the times of the rule:
  //   advisory once the pedestrian is tracked (~0.27 s after it appears at 2 s; TTC < 6 s);
  //   warning at the first tick with TTC <= T_warn = 3.8425 s: the distance criterion starts
  //     0.8 m / 13.889 m/s = 0.058 s before the car's front reaches the pedestrian at 8 s, so
  //     TTC = 7.942 - t rounded up to the 0.05 s prediction step: t = 4.2 s (63rd tick);
  //   imminent at TTC <= T_imm = 2.9361 s: t = 5.0667 s (76th tick).
  EXPECT_NEAR(FirstAt(ev, Level::kAdvisory), 2.2667, 1e-3);
  EXPECT_NEAR(FirstAt(ev, Level::kWarning), 4.2, 1e-3);
  EXPECT_NEAR(FirstAt(ev, Level::kImminent), 5.0667, 1e-3);
  Level prev = Level::kNone;
  for (const auto& e : ev) {
    if (e.kind == EventKind::kCancel) break;
    EXPECT_GE(e.level, prev) << "at " << e.t_us;
    prev = e.level;
  }
  // What a decision carries.
  const WarningEvent* w = nullptr;
  for (const auto& e : ev) {
    if (e.level == Level::kWarning) {
      w = &e;
      break;
    }
  }
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->crosswalk_id, "cw1");
  EXPECT_FALSE(w->p_cross.has_value());
  EXPECT_EQ(w->hypothesis, PedestrianHypothesis::kMoving);
  EXPECT_NEAR(w->time_to_conflict_s, (w->conflict_t_us - w->t_us) * 1e-6, 1e-9);
  EXPECT_NEAR(w->conflict_t_us * 1e-6, 7.95, 1e-6);  // 7.942 rounded up to the 0.05 s grid
  EXPECT_NEAR(w->conflict_point_m.x, 0, 1e-6);
  EXPECT_NEAR(w->conflict_point_m.y, -2.2 - 1.389 * 0.05, 0.01);  // the pedestrian at 7.95 s
  EXPECT_NEAR(w->vehicle_speed_mps, kV50, 0.01);
  EXPECT_NEAR(w->vehicle_position_m.x, -2.25 - kV50 * (8 - 4.2), 0.01);
  EXPECT_NEAR(w->pedestrian_velocity_mps.y, 1.389, 0.01);
  EXPECT_EQ(engine.stats().events_new, 1);
  EXPECT_EQ(engine.stats().events_cancel, 1);
  EXPECT_TRUE(engine.ActiveConflicts().empty());
}

TEST(WarningEngine, LostVehicleCancelsItsConflict) {
  WarningEngine engine(MainSite());
  Cpna s;
  s.car_visible = [](double t) { return t < 5.0; };  // last seen at 4.9333 s
  const auto ev = RunCpna(engine, s, 7);
  ASSERT_FALSE(ev.empty());
  const WarningEvent& last = ev.back();
  EXPECT_EQ(last.kind, EventKind::kCancel);
  EXPECT_EQ(last.reason, "vehicle lost");
  EXPECT_EQ(last.level, Level::kNone);
  // Dropped at the first tick more than lost_after_s (1 s) after the last observation.
  EXPECT_NEAR(last.t_us * 1e-6, 74 / 15.0 + 1 + 1 / 15.0, 1e-3);
  for (const auto& e : ev) EXPECT_EQ(e.conflict_id, ev.front().conflict_id);
}

TEST(WarningEngine, GlitchDoesNotCancelAndRenewTheConflict) {
  // A detector glitch: at 4.0 and 4.0667 s the pedestrian is reported 3 m off, on the pavement
  // far from the road; its prediction leaves the car's path for a few ticks.
  Cpna s;
  s.ped_hook = [](double t, PedestrianObservation* p) {
    if (t > 3.99 && t < 4.07) p->position_m.y -= 3.0;
  };
  WarningEngine engine(MainSite());
  const auto ev = RunCpna(engine, s, 7.9);
  int news = 0;
  for (const auto& e : ev) {
    news += e.kind == EventKind::kNew;
    EXPECT_NE(e.kind, EventKind::kCancel) << "at " << e.t_us;
  }
  EXPECT_EQ(news, 1);
  // Without the hysteresis the same glitch cancels the conflict and issues a new id.
  EngineConfig raw;
  raw.clear_hold_s = 0;
  raw.onset_ticks = 1;
  WarningEngine bare(MainSite(), raw);
  const auto ev2 = RunCpna(bare, s, 7.9);
  int news2 = 0, cancels2 = 0;
  for (const auto& e : ev2) {
    news2 += e.kind == EventKind::kNew;
    cancels2 += e.kind == EventKind::kCancel;
  }
  EXPECT_GE(cancels2, 1);
  EXPECT_GE(news2, 2);
}

TEST(WarningEngine, NoisyCrossingWarnsOnTimeWithoutFlicker) {
  // sigma 0.3 m on every position, 10 seeds: one conflict (no cancel / renew) up to the
  // collision, levels never step down before it, the first warning near the noise-free 4.2 s.
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    Cpna s;
    s.noise_m = 0.3;
    s.seed = seed;
    WarningEngine engine(MainSite());
    const auto ev = RunCpna(engine, s, 7.9);
    int news = 0;
    Level prev = Level::kNone;
    for (const auto& e : ev) {
      news += e.kind == EventKind::kNew;
      EXPECT_NE(e.kind, EventKind::kCancel) << "seed " << seed << " at " << e.t_us;
      EXPECT_GE(e.level, prev) << "seed " << seed << " at " << e.t_us;
      prev = e.level;
    }
    EXPECT_EQ(news, 1) << "seed " << seed;
    // Tolerance: the filtered car speed has sigma ~0.3 m/s at this noise (~3 % of the 3.8 s
    // time to conflict, 0.12 s); 3 sigma either side plus one tick.
    EXPECT_NEAR(FirstAt(ev, Level::kWarning), 4.2, 0.43) << "seed " << seed;
  }
}

TEST(WarningEngine, NoisyStandingPedestrianNeverWarns) {
  // A pedestrian waits at the kerb for 60 s (sigma 0.3 m, no intention estimate) while a car
  // passes every 6 s at 50 km/h: no event at all.
  WarningEngine engine(MainSite());
  GaussianNoise noise(3);
  int events = 0;
  for (int k = 0; k <= 60 * 15; ++k) {
    const double t = k / 15.0;
    TickInput tick;
    tick.t_us = Us(t);
    PedestrianObservation p;
    p.id = 1;
    p.t_us = tick.t_us;
    p.position_m = cv::Point2d(0, -4.0) + 0.3 * noise.NextPoint();
    p.sigma_m = 0.3;
    tick.pedestrians.push_back(p);
    const int car = static_cast<int>(t / 6);
    VehicleObservation v;
    v.id = 100 + car;
    v.t_us = tick.t_us;
    v.position_m = cv::Point2d(-60 + kV50 * (t - 6 * car), -1.75) + 0.3 * noise.NextPoint();
    v.sigma_m = 0.3;
    tick.vehicles.push_back(v);
    events += static_cast<int>(engine.Process(tick).size());
  }
  EXPECT_EQ(events, 0);
  EXPECT_GT(engine.stats().pairs_assessed, 850);  // it did look (901 ticks)
}

// A pedestrian standing at the kerb of cw1 (y = -4.0) with the given P(crossing); a car at
// 50 km/h reaches x = 0 at t = 7 s.
std::vector<WarningEvent> Waiting(std::optional<double> p_cross) {
  WarningEngine engine(MainSite());
  std::vector<WarningEvent> all;
  for (int k = 0; k <= 9 * 15; ++k) {
    const double t = k / 15.0;
    TickInput tick;
    tick.t_us = Us(t);
    PedestrianObservation p;
    p.id = 1;
    p.t_us = tick.t_us;
    p.position_m = {0, -4.0};
    p.sigma_m = 0;
    if (p_cross) p.p_cross = {{1.0, 0.1}, {1.5, *p_cross}, {3.0, 0.05}};  // 1.5 s is used
    tick.pedestrians.push_back(p);
    VehicleObservation v;
    v.id = 1;
    v.t_us = tick.t_us;
    v.position_m = {-2.25 - kV50 * (7 - t), -1.75};
    tick.vehicles.push_back(v);
    for (const auto& e : engine.Process(tick)) all.push_back(e);
  }
  return all;
}

TEST(WarningEngine, StandingPedestrianStartsOnlyWithIntention) {
  EXPECT_TRUE(Waiting(std::nullopt).empty());
  EXPECT_TRUE(Waiting(0.49).empty());
  const auto ev = Waiting(0.5);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.front().hypothesis, PedestrianHypothesis::kStarting);
  ASSERT_TRUE(ev.front().p_cross.has_value());
  EXPECT_DOUBLE_EQ(*ev.front().p_cross, 0.5);
  // Hypothesis: it starts now at 1.4 m/s north. Its last predicted sample touching the car's
  // footprint (disk within 0.3 m) is at 2.45 s, y = -0.57: 1.18 m from the lane centre, so the
  // car covers it once its front is at x = -sqrt(0.3^2 - 0.28^2) = -0.108 m (t = 6.9922 s).
  // PET = (that time, on the 0.05 s grid) - 2.45 s < 1 s from t = 6.9922 - 3.40 = 3.592 s: the
  // first tick is 3.6 s, and after 2 ticks of onset it is issued at 3.667 s, already at level
  // warning (time to conflict 3.35 s < T_warn 3.84 s).
  EXPECT_NEAR(ev.front().t_us * 1e-6, 55 / 15.0, 1e-3);
  EXPECT_EQ(ev.front().level, Level::kWarning);
  EXPECT_EQ(ev.front().crosswalk_id, "cw1");
}

TEST(WarningEngine, ReportedSpeedAndHeadingGiveAFasterDecision) {
  // The pedestrian walks into the lane from t = 0; the car appears at t = 2 s, 2.9 s before the
  // conflict (its front reaches x = 0 at 4.9 s). With an OBU speed and heading it is ready
  // from its first report; from camera positions alone the filter needs several ticks.
  auto run = [](bool reports) {
    WarningEngine engine(MainSite());
    for (int k = 0; k <= 5 * 15; ++k) {
      const double t = k / 15.0;
      TickInput tick;
      tick.t_us = Us(t);
      PedestrianObservation p;
      p.id = 1;
      p.t_us = tick.t_us;
      p.position_m = {0, -1.75 + 1.4 * (t - 4.9)};
      p.sigma_m = 0.05;
      tick.pedestrians.push_back(p);
      if (t >= 2 - 1e-9) {
        VehicleObservation v;
        v.id = 1;
        v.t_us = tick.t_us;
        v.position_m = {-2.25 - 10 * (4.9 - t), -1.75};
        v.sigma_m = 0.3;
        if (reports) {
          v.speed_mps = 10;
          v.heading_compass_deg = 90;  // east
        }
        tick.vehicles.push_back(v);
      }
      for (const auto& e : engine.Process(tick)) {
        if (e.kind == EventKind::kNew) return e.t_us * 1e-6;
      }
    }
    return -1.0;
  };
  const double with = run(true), without = run(false);
  EXPECT_NEAR(with, 2 + 1 / 15.0, 1e-3);  // onset: 2 ticks
  EXPECT_GT(without, with + 0.1);
}

TEST(WarningEngine, BadObservationsAreCountedAndSkipped) {
  WarningEngine engine(MainSite());
  TickInput tick;
  tick.t_us = Us(1);
  PedestrianObservation good;
  good.id = 1;
  good.t_us = Us(1);
  good.position_m = {0, -5};
  PedestrianObservation nan = good, future = good, bad_p = good, bad_sigma = good;
  nan.id = 2;
  nan.position_m.x = std::numeric_limits<double>::quiet_NaN();
  future.id = 3;
  future.t_us = Us(1.5);  // after the tick
  bad_p.id = 4;
  bad_p.p_cross = {{1.5, 1.5}};
  bad_sigma.id = 5;
  bad_sigma.sigma_m = -1;
  VehicleObservation car;
  car.id = 1;
  car.t_us = Us(1);
  car.position_m = {-40, -1.75};
  VehicleObservation bad_len = car, bad_speed = car;
  bad_len.id = 2;
  bad_len.length_m = 0;
  bad_speed.id = 3;
  bad_speed.speed_mps = std::numeric_limits<double>::infinity();
  tick.pedestrians = {good, nan, future, bad_p, bad_sigma};
  tick.vehicles = {car, bad_len, bad_speed};
  EXPECT_TRUE(engine.Process(tick).empty());
  EXPECT_EQ(engine.stats().observations, 8);
  EXPECT_EQ(engine.stats().rejected_observations, 6);
  // An observation older than the track's last one, and a tick that goes back in time.
  TickInput next;
  next.t_us = Us(1.1);
  PedestrianObservation old = good;
  old.t_us = Us(0.9);
  next.pedestrians = {old};
  engine.Process(next);
  EXPECT_EQ(engine.stats().rejected_observations, 7);
  TickInput back;
  back.t_us = Us(1.0);
  EXPECT_TRUE(engine.Process(back).empty());
  EXPECT_EQ(engine.stats().rejected_ticks, 1);
}

TEST(WarningEngine, InvalidSiteOrConfigIsRejectedWithItsName) {
  SiteGeometry s = MainSite();
  s.crosswalks[0].polygon_m = {{0, 0}, {4, 4}, {4, 0}, {0, 4}};  // bow tie
  try {
    WarningEngine e(s);
    FAIL() << "accepted a self-intersecting crosswalk";
  } catch (const core::Error& err) {
    EXPECT_NE(std::string(err.what()).find("site.crosswalks[0].polygon_m ('cw1')"),
              std::string::npos)
        << err.what();
    EXPECT_NE(std::string(err.what()).find("self-intersecting"), std::string::npos);
  }
  s = MainSite();
  s.lanes[1].id = "eastbound";
  EXPECT_THROW(WarningEngine e(s), core::Error);
  s = MainSite();
  s.lanes[0].centerline_m = {{0, 0}};
  EXPECT_THROW(WarningEngine e(s), core::Error);
  s = MainSite();
  s.lanes[0].width_m = 0;
  EXPECT_THROW(WarningEngine e(s), core::Error);
  EngineConfig c;
  c.pet_clear_s = 0.5;  // below pet_serious_s
  EXPECT_THROW(WarningEngine e(MainSite(), c), core::Error);
}

}  // namespace
}  // namespace p2cws::warn
