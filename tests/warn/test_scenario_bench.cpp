// The scenario bench over the project's own scenarios (tests/scenarios, written by
// make_scenarios.py): every one passes, and a few are checked in detail against the numbers
// derived in their descriptions.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "core/error.h"
#include "warn/scenario_bench.h"

namespace p2cws::warn {
namespace {

const std::string kDir = std::string(P2CWS_SOURCE_DIR) + "/tests/scenarios";

const BenchReport& Report() {
  static const BenchReport r = RunScenarioDir(kDir);
  return r;
}

const ScenarioResult& Get(const std::string& file) {
  for (const auto& r : Report().results) {
    if (r.file == file) return r;
  }
  ADD_FAILURE() << "no scenario " << file;
  static const ScenarioResult none;
  return none;
}

// First time (scenario seconds) the pair reached `level`; -1 if never.
double First(const ScenarioResult& r, int64_t ped, int64_t veh, Level level) {
  for (const auto& f : r.first_warnings) {
    if (f.pedestrian == ped && f.vehicle == veh && f.level == level) return f.t_s;
  }
  return -1;
}

TEST(ScenarioBench, EveryOwnScenarioPasses) {
  const BenchReport& r = Report();
  EXPECT_GE(r.results.size(), 24u);
  for (const auto& s : r.results) {
    EXPECT_TRUE(s.error.empty()) << s.file << ": " << s.error;
    EXPECT_TRUE(s.pass) << s.file << ": " << s.outcome
                        << (s.warning_s ? " first warning at " + std::to_string(*s.warning_s)
                                        : std::string(" no warning"));
  }
  EXPECT_EQ(r.failed, 0);
  ASSERT_TRUE(r.sensitivity && r.specificity && r.median_lead_s);
  EXPECT_EQ(*r.sensitivity, 1.0);
  EXPECT_EQ(*r.specificity, 1.0);
  // Lead times are T_warn(v) + the distance-criterion margin at 20-60 km/h (2.6-4.3 s), less
  // where the situation is seen late (child: 1.7 s).
  EXPECT_GT(*r.median_lead_s, 2.6);
  EXPECT_LT(*r.median_lead_s, 4.3);
}

TEST(ScenarioBench, Cpna25At50KmhTimesAndLevels) {
  // From the file's derivation: warning due at 4.158 s; the distance criterion (0.5 m) starts
  // 0.058 s before the front reaches the pedestrian, and the engine decides at 15 Hz ticks with
  // a 0.05 s prediction step: the first tick with ceil((7.942 - t) / 0.05) * 0.05 <= 3.8425 is
  // t = 4.2 s. Tolerance: one tick either way (a different rounding of the tick clock).
  const ScenarioResult& r = Get("cpna25_50kmh.yaml");
  EXPECT_NEAR(First(r, 1, 1, Level::kWarning), 4.2, 1 / 15.0 + 1e-6);
  EXPECT_NEAR(First(r, 1, 1, Level::kImminent), 5.0667, 1 / 15.0 + 1e-6);  // T_imm 2.936 s
  EXPECT_NEAR(First(r, 1, 1, Level::kAdvisory), 2.2667, 1 / 15.0 + 1e-6);  // seen + 4 ticks
  EXPECT_NEAR(*r.lead_s, 3.8, 1 / 15.0 + 1e-6);
  // One id from new to cancel, carrying the crosswalk.
  std::map<uint64_t, int> ids;
  for (const auto& e : r.events) ++ids[e.conflict_id];
  EXPECT_EQ(ids.size(), 1u);
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events.front().kind, EventKind::kNew);
  EXPECT_EQ(r.events.back().kind, EventKind::kCancel);
  EXPECT_EQ(r.events.front().crosswalk_id, "cw1");
}

TEST(ScenarioBench, TurningCarIsPredictedAlongItsLane) {
  // The car enters the arc at 4.46 s; a straight-line prediction never meets the pedestrian
  // before that. The advisory comes while it still drives east on the main road.
  const ScenarioResult& r = Get("turning_car_curved_lane.yaml");
  const double adv = First(r, 1, 1, Level::kAdvisory);
  ASSERT_GT(adv, 0);
  EXPECT_LT(adv, 2.5);
  for (const auto& e : r.events) {
    if (e.kind == EventKind::kNew) {
      EXPECT_NEAR(e.vehicle_position_m.y, -1.75, 0.01);  // still on the straight
      EXPECT_GT(e.vehicle_velocity_mps.x, 4.9);          // heading east
      EXPECT_EQ(e.crosswalk_id, "cw2");
    }
  }
  EXPECT_NEAR(First(r, 1, 1, Level::kWarning), 5.333, 1 / 15.0 + 1e-6);  // due 5.465 - 0.12
}

TEST(ScenarioBench, ChildBehindParkedCarsIsImminentAtOnce) {
  const ScenarioResult& r = Get("cpnc50_child_parked_cars_30kmh.yaml");
  // First seen at 4.02 s: imminent 0.3 s later (4 positions, then 2 ticks of onset), no earlier
  // level; the parked cars never conflict; mid-block, so no crosswalk.
  EXPECT_EQ(First(r, 1, 1, Level::kAdvisory), -1);
  EXPECT_EQ(First(r, 1, 1, Level::kWarning), -1);
  EXPECT_NEAR(First(r, 1, 1, Level::kImminent), 4.333, 1 / 15.0 + 1e-6);
  for (const auto& f : r.first_warnings) EXPECT_EQ(f.vehicle, 1);
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events.front().crosswalk_id, "");
}

TEST(ScenarioBench, OnlyTheConflictingPairOfTwoPedestriansAndTwoVehiclesWarns) {
  const ScenarioResult& r = Get("two_pedestrians_two_vehicles.yaml");
  for (const auto& f : r.first_warnings) {
    EXPECT_TRUE(f.pedestrian == 2 && f.vehicle == 2)
        << "pair (" << f.pedestrian << ", " << f.vehicle << ") at " << f.t_s;
  }
  EXPECT_NEAR(First(r, 2, 2, Level::kWarning), 4.533, 1 / 15.0 + 1e-6);  // due 4.566 - 0.072
}

TEST(ScenarioBench, YieldingCarAdvisoryIsCancelledOnceTheBrakingIsSeen) {
  // Brake onset 2.21 s; without the braking a warning would be due at ~4.6 s. The deceleration
  // (1.8 m/s^2) is significant after ~0.6 s: the advisory is cancelled well before.
  const ScenarioResult& r = Get("yielding_car_50kmh.yaml");
  EXPECT_EQ(r.max_level, Level::kAdvisory);
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events.back().kind, EventKind::kCancel);
  EXPECT_LT(r.events.back().t_us * 1e-6, 4.0);
}

TEST(ScenarioBench, IntentionStartsTheWaitingPedestrian) {
  const ScenarioResult& high = Get("waiting_high_intention_50kmh.yaml");
  ASSERT_FALSE(high.events.empty());
  EXPECT_EQ(high.events.front().hypothesis, PedestrianHypothesis::kStarting);
  EXPECT_EQ(*high.events.front().p_cross, 0.8);
  EXPECT_TRUE(Get("waiting_low_intention_50kmh.yaml").events.empty());
}

TEST(ScenarioBench, NoisyScenariosAreDeterministic) {
  const Scenario s = LoadScenario(kDir + "/noisy_cpna50_40kmh.yaml");
  const ScenarioResult a = RunScenario(s), b = RunScenario(s);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].t_us, b.events[i].t_us);
    EXPECT_EQ(a.events[i].level, b.events[i].level);
    EXPECT_EQ(a.events[i].conflict_point_m, b.events[i].conflict_point_m);
  }
  // The noise-free twin warns at 4.533 s (due 4.566 - 0.072); with 0.3 m within 3 sigma of the
  // time-to-conflict noise (0.3 s) either side.
  ASSERT_TRUE(a.warning_s);
  EXPECT_NEAR(*a.warning_s, 4.533, 0.3 + 1 / 15.0);
}

// Issue 22, item 5: the noisy scenarios hold for other noise draws, not only for their seed 7
// (docs/WARNINGS.md, "Noisy crossings over 50 seeds": the 40 km/h crossing warns at 4.13-4.93 s,
// by_s 4.98 s; the two negatives never warn).
TEST(ScenarioBench, NoisyScenariosHoldForEverySeed) {
  for (const char* file : {"noisy_cpna50_40kmh.yaml", "walking_parallel_noisy.yaml",
                           "noisy_waiting_no_intention.yaml"}) {
    Scenario s = LoadScenario(kDir + "/" + file);
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      s.seed = seed;
      const ScenarioResult r = RunScenario(s);
      EXPECT_TRUE(r.pass) << file << " seed " << seed << ": " << r.outcome;
    }
  }
}

TEST(ScenarioBench, ABadFileIsReportedAndTheOthersStillRun) {
  const auto dir = std::filesystem::temp_directory_path() / "p2cws_warn_bench";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kDir + "/cpna25_50kmh.yaml", dir / "a_good.yaml");
  std::ifstream in(kDir + "/walking_away_50kmh.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("rate_hz: 15"), 11, "rate_hz: .nan");
  std::ofstream(dir / "b_bad.yaml") << text;
  std::ofstream(dir / "notes.txt") << "not a scenario";
  const BenchReport r = RunScenarioDir(dir.string());
  ASSERT_EQ(r.results.size(), 2u);
  EXPECT_TRUE(r.results[0].pass);
  EXPECT_EQ(r.results[1].file, "b_bad.yaml");
  EXPECT_FALSE(r.results[1].pass);
  EXPECT_NE(r.results[1].error.find("b_bad.yaml: rate_hz (line"), std::string::npos)
      << r.results[1].error;
  EXPECT_EQ(r.errors, 1);
  EXPECT_EQ(*r.sensitivity, 1.0);  // errors count in neither rate
  EXPECT_FALSE(r.specificity.has_value());
  const std::string table = FormatBenchTable(r);
  EXPECT_NE(table.find("FAIL (error)"), std::string::npos) << table;
  EXPECT_NE(table.find("advisory>warning>imminent"), std::string::npos) << table;
  std::filesystem::remove_all(dir);
  EXPECT_THROW(RunScenarioDir(dir.string()), core::Error);  // gone
}

}  // namespace
}  // namespace p2cws::warn
