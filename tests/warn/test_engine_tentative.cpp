// Tentative pedestrians (docs/WARNINGS.md, "Tentative pedestrians"): an unconfirmed track's
// conflict is issued like any other but at most at level `warning`, marked `tentative`; the tick
// its track is confirmed the level escalates to what the physics says.
#include <gtest/gtest.h>

#include <cmath>

#include "warn/engine.h"
#include "warn/event_json.h"

namespace p2cws::warn {
namespace {

int64_t Us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

SiteGeometry Site() {
  SiteGeometry s;
  s.crosswalks.push_back({"cw1", {{-2, -3.5}, {2, -3.5}, {2, 3.5}, {-2, 3.5}}});
  s.roads.push_back({"main", {{-200, -3.5}, {80, -3.5}, {80, 3.5}, {-200, 3.5}}});
  s.lanes.push_back({"eastbound", {{-200, -1.75}, {80, -1.75}}, 3.5});
  return s;
}

// CPNA-25 at 50 km/h as in test_engine.cpp (pedestrian from 2 s, car's front at x = 0 at 8 s):
// untouched, warning at 4.2 s and imminent at 5.0667 s. The pedestrian is tentative before
// `confirmed_at_s`.
std::vector<WarningEvent> RunCpna(double confirmed_at_s) {
  WarningEngine engine(Site());
  std::vector<WarningEvent> all;
  const double vp = 5 / 3.6, vc = 50 / 3.6;
  for (int k = 0; k / 15.0 <= 10 + 1e-9; ++k) {
    const double t = k / 15.0;
    TickInput tick;
    tick.t_us = Us(t);
    if (t >= 2 - 1e-9) {
      PedestrianObservation p;
      p.id = 1;
      p.t_us = tick.t_us;
      p.position_m = {0, -2.2 + vp * (t - 8)};
      p.sigma_m = 0;
      p.tentative = t < confirmed_at_s - 1e-9;
      tick.pedestrians.push_back(p);
    }
    VehicleObservation v;
    v.id = 7;
    v.t_us = tick.t_us;
    v.position_m = {-2.25 - vc * (8 - t), -1.75};
    v.sigma_m = 0;
    tick.vehicles.push_back(v);
    for (const auto& e : engine.Process(tick)) all.push_back(e);
  }
  return all;
}

double FirstAt(const std::vector<WarningEvent>& ev, Level level) {
  for (const auto& e : ev)
    if (e.kind != EventKind::kCancel && e.level >= level) return e.t_us * 1e-6;
  return -1;
}

TEST(TentativePedestrian, ConfirmedThroughoutIsUnchanged) {
  const auto ev = RunCpna(0);
  EXPECT_NEAR(FirstAt(ev, Level::kWarning), 4.2, 1e-3);
  EXPECT_NEAR(FirstAt(ev, Level::kImminent), 5.0667, 1e-3);
  for (const auto& e : ev) EXPECT_FALSE(e.tentative);
}

TEST(TentativePedestrian, CappedAtWarningUntilConfirmedThenImminentAtOnce) {
  const auto ev = RunCpna(6.0);
  // Issued as early as before (advisory at 2.27 s, warning at 4.2 s), never imminent while
  // tentative: imminent from the first confirmed tick, 6.0 s (the 90th tick), not 5.07 s.
  EXPECT_NEAR(FirstAt(ev, Level::kAdvisory), 2.2667, 1e-3);
  EXPECT_NEAR(FirstAt(ev, Level::kWarning), 4.2, 1e-3);
  EXPECT_NEAR(FirstAt(ev, Level::kImminent), 6.0, 1e-3);
  int tentative = 0;
  for (const auto& e : ev) {
    if (e.kind == EventKind::kCancel) continue;
    EXPECT_EQ(e.tentative, e.t_us < Us(6.0)) << e.t_us;
    if (e.tentative) {
      ++tentative;
      EXPECT_LE(e.level, Level::kWarning) << e.t_us;
    }
  }
  EXPECT_GT(tentative, 30);  // 10 Hz from 2.27 s to 6 s
  // The event JSON carries the mark.
  EXPECT_EQ(EventToJson(ev.front())["tentative"], true);
  EXPECT_EQ(EventToJson(ev.back())["tentative"], false);
}

TEST(TentativePedestrian, NeverConfirmedNeverImminent) {
  const auto ev = RunCpna(1e9);
  EXPECT_NEAR(FirstAt(ev, Level::kWarning), 4.2, 1e-3);
  EXPECT_EQ(FirstAt(ev, Level::kImminent), -1);
}

}  // namespace
}  // namespace p2cws::warn
