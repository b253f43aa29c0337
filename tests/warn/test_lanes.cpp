// Issue 22: the lane graph's rules, routes and their probabilities, curve-speed and stop-line
// prediction, the signal replay file, the scenario keys, and the engine on the intersection
// scenarios (tests/scenarios, written by make_scenarios.py).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "core/lane_graph.h"
#include "warn/routes.h"
#include "warn/scenario.h"
#include "warn/scenario_bench.h"
#include "warn/signals.h"

namespace p2cws::warn {
namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kDir = std::string(P2CWS_SOURCE_DIR) + "/tests/scenarios/";

// --- Lane graph -------------------------------------------------------------------------------

std::vector<core::LaneGraphNode> Chain() {
  return {
      {"a", {"b"}, {0, 0}, {10, 0}}, {"b", {"c"}, {10, 0}, {20, 0}}, {"c", {}, {20, 0}, {30, 0}}};
}

TEST(LaneGraph, AValidChainPasses) { EXPECT_FALSE(core::CheckLaneGraph(Chain())); }

TEST(LaneGraph, NamesTheLaneTheKeyAndTheProblem) {
  auto g = Chain();
  g[1].next = {"c", "nowhere"};
  auto p = core::CheckLaneGraph(g);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->lane, 1u);
  EXPECT_EQ(p->key, "next[1]");
  EXPECT_EQ(p->what, "lane 'b': no lane 'nowhere' in the site");

  g = Chain();
  g[2].next = {"a"};  // c ends at (30, 0), a starts 30 m away: allowed, but a cycle
  p = core::CheckLaneGraph(g);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->lane, 2u);
  EXPECT_EQ(p->key, "next[0]");
  EXPECT_EQ(p->what, "the lanes form a cycle: 'a' -> 'b' -> 'c' -> 'a'");

  g = Chain();
  g[2].start_m = {70, 0};  // 50 m after b's end
  p = core::CheckLaneGraph(g);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->lane, 1u);
  EXPECT_NE(p->what.find("lane 'c' starts 50 m from the end of lane 'b'"), std::string::npos)
      << p->what;

  g = Chain();
  g[0].next = {"a"};
  EXPECT_EQ(core::CheckLaneGraph(g)->what, "lane 'a' names itself");
  g[0].next = {"b", "b"};
  EXPECT_EQ(core::CheckLaneGraph(g)->what, "lane 'a' names 'b' twice");
}

// --- Routes -----------------------------------------------------------------------------------

// An approach along y = 0 to (0, 0), then a left quarter circle of radius 10 (centre (0, 10))
// into x = 10 northwards; a straight successor; a right one of radius 5.
std::vector<Lane> Fork() {
  Lane approach{"approach", {{-50, 0}, {0, 0}}, 3.5, {"straight", "left", "right"}};
  Lane straight{"straight", {{0, 0}, {60, 0}}, 3.5};
  Lane left{"left", {}, 3.5};
  Lane right{"right", {}, 3.5};
  for (int i = 0; i <= 30; ++i) {
    const double a = kPi / 2 * i / 30;
    left.centerline_m.emplace_back(10 * std::sin(a), 10 - 10 * std::cos(a));
    right.centerline_m.emplace_back(5 * std::sin(a), -5 + 5 * std::cos(a));
  }
  left.centerline_m.emplace_back(10, 60);
  right.centerline_m.emplace_back(5, -60);
  return {approach, straight, left, right};
}

TEST(Routes, JoinsTheLanesAndFindsTheCurveSpeed) {
  const EngineConfig c;
  const auto lanes = Fork();
  const Route r = BuildRoute(lanes, {0, 2}, c);
  ASSERT_EQ(r.lane_start_s.size(), 2u);
  EXPECT_DOUBLE_EQ(r.lane_end_s[0], 50);
  EXPECT_DOUBLE_EQ(r.lane_start_s[1], 50);
  EXPECT_EQ(r.branches, 1);
  EXPECT_DOUBLE_EQ(r.prior, 1.0 / 3);
  double vmin = INFINITY;
  for (double v : r.vertex_vmax) vmin = std::min(vmin, v);
  EXPECT_NEAR(vmin, std::sqrt(3.0 * 10), 0.02 * std::sqrt(30.0));  // v_c = sqrt(a_lat R)
  // On a straight the radius is infinite: the junction of approach and straight successor.
  EXPECT_TRUE(std::isinf(BuildRoute(lanes, {0, 1}, c).vertex_vmax[1]));
  EXPECT_NEAR(RouteTurnDeg(r, 10), 90, 0.5);
  EXPECT_EQ(ManeuverOf(RouteTurnDeg(r, 10), c), Maneuver::kLeft);
  const Route rr = BuildRoute(lanes, {0, 3}, c);
  EXPECT_NEAR(RouteTurnDeg(rr, 10), -90, 0.5);
  EXPECT_EQ(ManeuverOf(RouteTurnDeg(rr, 10), c), Maneuver::kRight);
  EXPECT_EQ(RoutesFrom(lanes, 0, 0, 200, c).size(), 3u);
}

TEST(Routes, BridgesAJunctionWithACurveTangentToBothLanes) {
  // Ingress ends at (-10, 0) heading east, egress starts at (0, 10) heading north: the tangent
  // lines meet at (0, 0), so the bridge is the Bezier (-10, 0), (0, 0), (0, 10); at u = 1/2 it
  // passes (-2.5, 2.5).
  const std::vector<Lane> lanes = {{"in", {{-50, 0}, {-10, 0}}, 3.5, {"out"}},
                                   {"out", {{0, 10}, {0, 60}}, 3.5}};
  const Route r = BuildRoute(lanes, {0, 1}, EngineConfig{});
  bool found = false;
  for (const auto& p : r.line) found = found || core::Norm(p - cv::Point2d(-2.5, 2.5)) < 1e-9;
  EXPECT_TRUE(found);
  EXPECT_NEAR(r.lane_end_s[0], 40, 1e-9);
  EXPECT_GT(r.lane_start_s[1], 40 + 14.1);  // longer than the chord
}

TEST(Routes, CurveSpeedLikelihoodFollowsTheDecelerationNeeded) {
  const EngineConfig c;  // 2.5 m/s^2 plausible, 3.4 implausible, floor 0.02
  const Route r = BuildRoute(Fork(), {0, 2}, c);
  double a = -1;
  EXPECT_EQ(CurveSpeedLikelihood(r, 0, 5.0, c, &a), 1);  // below every curve speed
  EXPECT_EQ(a, 0);
  // 18 m/s; the curve speeds (>= 5.48 m/s) are needed from curve_probe_m (3 m) before the arc's
  // vertices, i.e. from 47-53 m on: (324 - 30) / (2 d) in [2.77, 3.13] m/s^2, between the two
  // thresholds.
  const double l = CurveSpeedLikelihood(r, 0, 18.0, c, &a);
  EXPECT_GT(a, 2.77);
  EXPECT_LT(a, 3.13);
  EXPECT_NEAR(l, 1 + (a - 2.5) / 0.9 * (0.02 - 1), 1e-12);
  // 10 m before at 20 m/s: >= (400 - 30) / 40 = 9.25 m/s^2: not turning.
  EXPECT_EQ(CurveSpeedLikelihood(r, 40, 20.0, c), 0.02);
}

TEST(Routes, WeightsOfIndicatorYawDecelerationAndOffset) {
  const EngineConfig c;
  const Route r = BuildRoute(Fork(), {0, 2}, c);
  VehicleEvidence ev;
  ev.speed_mps = 4;
  const double base_left = RouteWeight(r, 0, Maneuver::kLeft, ev, c);
  const double base_straight = RouteWeight(r, 0, Maneuver::kStraight, ev, c);
  EXPECT_DOUBLE_EQ(base_left, 1.0 / 3);
  ev.indicator = Indicator::kLeft;
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kLeft, ev, c), base_left * 0.75);
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kStraight, ev, c), base_straight * 0.02);
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kRight, ev, c), base_left * 0.02);
  ev.indicator = Indicator::kNone;
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kLeft, ev, c), base_left * 0.23);
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kStraight, ev, c), base_straight * 0.96);
  ev.indicator.reset();
  ev.yaw_rate_dps = 10;  // turning left
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kLeft, ev, c), base_left * 3);
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kRight, ev, c), base_left);
  ev.yaw_rate_dps = 2;  // below 5 deg/s: no evidence
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kLeft, ev, c), base_left);
  ev.yaw_rate_dps.reset();
  ev.accel_mps2 = -1;
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kRight, ev, c), base_left * 2);
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kStraight, ev, c), base_straight);
  ev.accel_mps2 = 0;
  ev.lateral_m = 0.6;  // left of the centre-line
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kLeft, ev, c), base_left * 1.5);
  EXPECT_DOUBLE_EQ(RouteWeight(r, 0, Maneuver::kRight, ev, c), base_left);
}

TEST(Routes, PredictionSlowsToTheCurveSpeedAndStopsAtTheLine) {
  EngineConfig c;
  c.horizon_s = 12;
  const Route r = BuildRoute(Fork(), {0, 2}, c);
  VehicleMotion m;
  m.position_m = {-50, 0};
  m.speed_mps = 10;
  const Trajectory t = PredictVehicleOnRoute(m, r, std::nullopt, c);
  const double vc = std::sqrt(3.0 * 10);
  double v_arc = 0;
  for (size_t k = 1; k < t.points.size(); ++k) {
    const auto& p = t.points[k];
    // The arc's first 60 degrees (its last vertices' probes reach the straight exit, where the
    // vehicle may speed up again from curve_probe_m before the exit on).
    if (p.position_m.x > 1 && p.position_m.y < 5) v_arc = std::max(v_arc, p.speed_mps);
    // Never braking harder than turn_decel_mps2 (2.5 m/s^2) for it; 2 % for the integration in
    // 0.01 s steps of an envelope that is evaluated at the steps' starts.
    EXPECT_GE(p.speed_mps - t.points[k - 1].speed_mps, -2.5 * 1.02 * c.step_s) << k;
  }
  EXPECT_GT(v_arc, 0.9 * vc);
  EXPECT_LT(v_arc, 1.03 * vc);  // the probe points lie on chords: R estimated up to ~5 % long
  EXPECT_LT(t.points[20].speed_mps, 10 + 1e-9);
  EXPECT_NEAR(t.points[10].position_m.x, -45, 1e-6);  // cruising at 10 m/s far from the curve
  // A stop with the centre at s = 30 (x = -20): at rest there, braking at <= 3 m/s^2.
  const Trajectory s = PredictVehicleOnRoute(m, r, 30.0, c);
  ASSERT_GE(s.rest_from, 0);
  EXPECT_NEAR(s.points.back().position_m.x, -20, 0.05);
  EXPECT_EQ(s.points.back().speed_mps, 0);
  // Braking from 10 m/s at 3 m/s^2 takes 16.7 m: it starts at x = -36.7 (t = 1.33 s) and rests
  // from t = 1.33 + 3.33 = 4.67 s.
  EXPECT_NEAR(s.rest_from * c.step_s, 4.67, 0.1);
}

// --- Signal replay ------------------------------------------------------------------------------

TEST(SignalReplay, HoldsEachStateUntilTheGroupsNextLine) {
  const SignalPlan p = ParseSignalReplay(
      "# a plan\n"
      "{\"t_s\": 0, \"group\": 1, \"state\": \"green\"}\n"
      "\n"
      "{\"t_s\": 9, \"group\": 1, \"state\": \"amber\"}\n"
      "{\"t_s\": 12, \"group\": 1, \"state\": \"red\"}\n"
      "{\"t_s\": 12.5, \"group\": 3, \"state\": \"green\"}\n",
      "s.jsonl");
  EXPECT_EQ(p.Groups(), (std::vector<int>{1, 3}));
  auto s = p.StatesAt(0.5);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[1].state, SignalState::kGreen);
  EXPECT_EQ(*s[1].next_change_us, 9000000);
  s = p.StatesAt(9.5);
  EXPECT_EQ(s[1].state, SignalState::kAmber);
  s = p.StatesAt(20);
  EXPECT_EQ(s[1].state, SignalState::kRed);
  EXPECT_FALSE(s[1].next_change_us);
  EXPECT_EQ(s[3].state, SignalState::kGreen);
}

TEST(SignalReplay, NamesTheFileAndLineOfABadLine) {
  const std::string ok = "{\"t_s\": 1, \"group\": 1, \"state\": \"red\"}\n";
  auto error = [&](const std::string& line) {
    try {
      ParseSignalReplay(ok + line + "\n", "sig.jsonl");
    } catch (const core::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("{\"t_s\": 2, \"group\": 300, \"state\": \"red\"}"),
            "sig.jsonl:2: group: 300 is outside 0..255 (SignalGroupID)");
  EXPECT_EQ(error("{\"t_s\": 2, \"group\": 1, \"state\": \"blue\"}"),
            "sig.jsonl:2: state: 'blue' is not red, amber or green");
  EXPECT_EQ(error("{\"t_s\": 0.5, \"group\": 1, \"state\": \"red\"}"),
            "sig.jsonl:2: t_s: 0.5 is before the previous line's time");
  EXPECT_EQ(error("{\"t_s\": 2, \"group\": 1}"), "sig.jsonl:2: missing key 'state'");
  EXPECT_EQ(error("{\"t_s\": 2, \"group\": 1, \"state\": \"red\", \"x\": 1}"),
            "sig.jsonl:2: unknown key 'x' (allowed: t_s, group, state)");
  EXPECT_NE(error("{\"t_s\": 2,").find("sig.jsonl:2: not a JSON object"), std::string::npos);
  EXPECT_EQ(error("{\"t_s\": \"2\", \"group\": 1, \"state\": \"red\"}"),
            "sig.jsonl:2: t_s: expected a number");
  try {
    ParseSignalReplay("\n# nothing\n", "empty.jsonl");
    ADD_FAILURE();
  } catch (const core::Error& e) {
    EXPECT_STREQ(e.what(), "empty.jsonl: no signal state in the file");
  }
}

// --- Scenario keys ------------------------------------------------------------------------------

const char* kLanes = R"(name: lanes
rate_hz: 10
site:
  crosswalks: [{id: cw1, polygon_m: [[-2, -3.5], [2, -3.5], [2, 3.5], [-2, 3.5]], signal_group: 3}]
  roads: []
  lanes:
    - {id: in, centerline_m: [[-100, -1.75], [-8, -1.75]], next: [out, left], signal_group: 1, stop_line_m: [[-8, -3.5], [-8, 0]]}
    - {id: out, centerline_m: [[-8, -1.75], [100, -1.75]]}
    - {id: left, centerline_m: [[-8, -1.75], [1.75, 8], [1.75, 80]]}
signals:
  - group: 1
    phases: [[0, green], [9, amber], [12, red]]
  - {group: 3, phases: [[0, red], [12.5, green]]}
pedestrians: []
vehicles:
  - {id: 1, path: [[0, -60, -1.75], [6, 20, -1.75]], indicator: left}
expect: {warn: false}
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string Error(const std::string& yaml) {
  try {
    ParseScenario(YAML::Load(yaml), "dir/s.yaml");
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioLanes, ReadsTheLaneGraphSignalsAndIndicator) {
  const Scenario s = ParseScenario(YAML::Load(kLanes), "dir/s.yaml");
  ASSERT_EQ(s.site.lanes.size(), 3u);
  EXPECT_EQ(s.site.lanes[0].next, (std::vector<std::string>{"out", "left"}));
  EXPECT_EQ(*s.site.lanes[0].signal_group, 1);
  ASSERT_EQ(s.site.lanes[0].stop_line_m.size(), 2u);
  EXPECT_EQ(s.site.lanes[0].stop_line_m[1], cv::Point2d(-8, 0));
  EXPECT_FALSE(s.site.lanes[1].signal_group);
  EXPECT_EQ(*s.site.crosswalks[0].signal_group, 3);
  EXPECT_EQ(*s.vehicles[0].indicator, Indicator::kLeft);
  EXPECT_EQ(s.signals.StatesAt(10)[1].state, SignalState::kAmber);
  EXPECT_EQ(s.signals.StatesAt(13)[3].state, SignalState::kGreen);
}

TEST(ScenarioLanes, LaneGraphAndSignalErrorsNameKeyAndLine) {
  EXPECT_EQ(Error(Replace(kLanes, "next: [out, left]", "next: [out, nowhere]")),
            "dir/s.yaml: site.lanes[0].next[1] (line 7): lane 'in': no lane 'nowhere' in the "
            "site");
  EXPECT_EQ(Error(Replace(kLanes, "[[-8, -1.75], [100, -1.75]]}",
                          "[[-8, -1.75], [100, -1.75]], next: [in]}")),
            "dir/s.yaml: site.lanes[1].next[0] (line 8): lane 'in' starts 200 m from the end of "
            "lane 'out' (at most 40 m: a successor continues the lane)");
  EXPECT_EQ(Error(Replace(kLanes, "signal_group: 1,", "signal_group: 5,")),
            "dir/s.yaml: site.lanes[0].signal_group (line 7): 'in' uses signal group 5, which "
            "`signals` does not define");
  EXPECT_EQ(Error(Replace(kLanes, "signal_group: 3}", "signal_group: 4}")),
            "dir/s.yaml: site.crosswalks[0].signal_group (line 4): 'cw1' uses signal group 4, "
            "which `signals` does not define");
  EXPECT_EQ(Error(Replace(kLanes, "[12, red]", "[12, blue]")),
            "dir/s.yaml: signals[0].phases[2] (line 12): state 'blue' is not red, amber or green");
  EXPECT_EQ(Error(Replace(kLanes, "[9, amber]", "[0, amber]")),
            "dir/s.yaml: signals[0].phases[1] (line 12): time is not after the previous phase's");
  EXPECT_EQ(Error(Replace(kLanes, "indicator: left", "indicator: hazard")),
            "dir/s.yaml: vehicles[0].indicator (line 16): 'hazard' is not left, right or none");
  EXPECT_EQ(Error(Replace(kLanes, "[[-8, -3.5], [-8, 0]]", "[[-8, -3.5]]")),
            "dir/s.yaml: site.lanes[0].stop_line_m (line 7): expected two points [[x, y], [x, y]]");
  // Without `signals`, a group a lane uses is undefined.
  std::string no_signals = kLanes;
  no_signals.erase(no_signals.find("signals:"),
                   no_signals.find("pedestrians:") - no_signals.find("signals:"));
  EXPECT_EQ(Error(no_signals),
            "dir/s.yaml: site.lanes[0].signal_group (line 7): 'in' uses signal group 1, which "
            "`signals` does not define");
}

// --- The engine on the intersection scenarios ---------------------------------------------------

ScenarioResult RunFile(const std::string& file) { return RunScenario(LoadScenario(kDir + file)); }

double First(const ScenarioResult& r, int64_t veh, Level level) {
  for (const auto& f : r.first_warnings) {
    if (f.vehicle == veh && f.level == level) return f.t_s;
  }
  return -1;
}

TEST(IntersectionScenarios, TheLeftTurnHypothesisWarnsAndSaysLeft) {
  const ScenarioResult r = RunFile("cpta_left_far_15kmh.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  bool warned = false;
  for (const auto& e : r.events) {
    if (e.kind == EventKind::kCancel || e.level < Level::kWarning) continue;
    warned = true;
    EXPECT_EQ(e.maneuver, Maneuver::kLeft);
    EXPECT_GE(e.maneuver_p, 0.1);
    EXPECT_EQ(e.crosswalk_id, "cw-north");
  }
  EXPECT_TRUE(warned);
  // Right turn: says right.
  const ScenarioResult rr = RunFile("cpta_right_near_10kmh.yaml");
  ASSERT_FALSE(rr.events.empty());
  EXPECT_EQ(rr.events.front().maneuver, Maneuver::kRight);
}

TEST(IntersectionScenarios, TheIndicatorRaisesTheTurnsProbability) {
  const ScenarioResult plain = RunFile("cpta_right_far_15kmh.yaml");
  const ScenarioResult shown = RunFile("cpta_right_near_15kmh_indicator.yaml");
  ASSERT_FALSE(plain.events.empty());
  ASSERT_FALSE(shown.events.empty());
  EXPECT_LT(plain.events.front().maneuver_p, 0.7);
  EXPECT_GT(shown.events.front().maneuver_p, 0.9);  // 0.75 / (0.75 + 2 x 0.02 x ...)
}

TEST(IntersectionScenarios, AStraightCarPastTheLeftArmIsNotWarned) {
  const ScenarioResult r = RunFile("straight_past_left_arm_30kmh.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  EXPECT_LT(r.max_level, Level::kWarning);
  for (const auto& e : r.events) EXPECT_EQ(e.maneuver, Maneuver::kLeft);
}

TEST(IntersectionScenarios, ARedLightRunnerIsWarnedAtOnceAndOnlyOnceItCannotStop) {
  const ScenarioResult r = RunFile("red_light_runner_40kmh.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  ASSERT_FALSE(r.events.empty());
  const WarningEvent& e = r.events.front();
  EXPECT_EQ(e.kind, EventKind::kNew);
  EXPECT_GE(e.level, Level::kWarning);  // no advisory first
  EXPECT_TRUE(e.red_light_runner);
  // It could stop until its front was 31.69 m before the line, at t = 4.968 s.
  EXPECT_GE(e.t_us * 1e-6, 4.968 - 1e-6);
  EXPECT_LE(e.t_us * 1e-6, 4.968 + 1 / 15.0 + 1e-6);
  // The same car approaching a green: an ordinary conflict, warned at T_warn (due 4.566 s).
  Scenario s = LoadScenario(kDir + "red_light_runner_40kmh.yaml");
  s.signals.phases[1] = {{0.0, SignalState::kGreen}};
  const ScenarioResult g = RunScenario(s);
  ASSERT_FALSE(g.events.empty());
  EXPECT_FALSE(g.events.front().red_light_runner);
  EXPECT_EQ(g.events.front().level, Level::kAdvisory);
}

TEST(IntersectionScenarios, ACarStoppingAtRedIsNoConflict) {
  const ScenarioResult r = RunFile("stopping_at_red_40kmh.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  for (const auto& e : r.events) EXPECT_FALSE(e.red_light_runner);
}

TEST(IntersectionScenarios, ACarThatCanStopAtAmberIsPredictedToStop) {
  const ScenarioResult r = RunFile("amber_stop_40kmh.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  EXPECT_LT(r.max_level, Level::kWarning);
  for (const auto& e : r.events) EXPECT_FALSE(e.red_light_runner);
  // Facing green the same car is warned (T_warn due 4.566 s, before its braking at 4.8 s).
  Scenario s = LoadScenario(kDir + "amber_stop_40kmh.yaml");
  Scenario green = s;
  green.signals.phases[1] = {{0.0, SignalState::kGreen}};
  EXPECT_GE(RunScenario(green).max_level, Level::kWarning);
  // Amber from the start (an onset the engine did not see): the full 1.0 s reaction at every
  // tick; the driver's own reaction then outlasts it (its brake is seen after the front passed
  // 31.69 m) and it is warned: the reaction counted from the seen onset is what prevents it.
  Scenario unseen = s;
  unseen.signals.phases[1] = {{0.0, SignalState::kAmber}};
  EXPECT_GE(RunScenario(unseen).max_level, Level::kWarning);
}

TEST(IntersectionScenarios, ACarTooCloseToStopAtAmberGoesOnAndIsNoRunner) {
  const ScenarioResult r = RunFile("amber_too_close_to_stop_40kmh.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  ASSERT_FALSE(r.events.empty());
  EXPECT_GE(r.max_level, Level::kWarning);
  for (const auto& e : r.events) {
    EXPECT_FALSE(e.red_light_runner);
    EXPECT_EQ(e.maneuver, Maneuver::kStraight);
  }
  // The same car facing red at that moment cannot stop either: a red-light runner.
  Scenario s = LoadScenario(kDir + "amber_too_close_to_stop_40kmh.yaml");
  s.signals.phases[1] = {{0.0, SignalState::kGreen}, {4.0, SignalState::kRed}};
  const ScenarioResult red = RunScenario(s);
  bool runner = false;
  for (const auto& e : red.events) runner = runner || e.red_light_runner;
  EXPECT_TRUE(runner);
}

TEST(IntersectionScenarios, ARedPedestrianSignalLowersTheStartingPrior) {
  Scenario s = LoadScenario(kDir + "waiting_at_red_p06_40kmh.yaml");
  EXPECT_TRUE(RunScenario(s).events.empty());
  // Without the pedestrian signal P 0.6 >= p_enter starts them: warned.
  for (auto& cw : s.site.crosswalks) cw.signal_group.reset();
  const ScenarioResult open = RunScenario(s);
  EXPECT_GE(open.max_level, Level::kWarning);
}

TEST(IntersectionScenarios, AWalkTurningGreenStartsTheWaitingPedestrian) {
  Scenario s = LoadScenario(kDir + "walk_onset_waiting_pedestrian_left_15kmh.yaml");
  const ScenarioResult r = RunScenario(s);
  EXPECT_TRUE(r.pass) << r.outcome;
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events.front().hypothesis, PedestrianHypothesis::kStarting);
  // Without the onset rule (the walk stays red) the warning comes only once they walk: late.
  s.signals.phases[3] = {{0.0, SignalState::kRed}};
  const ScenarioResult late = RunScenario(s);
  EXPECT_FALSE(late.pass);
}

TEST(IntersectionScenarios, OnlyTheTurningVehicleOfTwoWarns) {
  const ScenarioResult r = RunFile("two_vehicles_one_turning.yaml");
  EXPECT_TRUE(r.pass) << r.outcome;
  EXPECT_EQ(First(r, 2, Level::kAdvisory), -1);
  EXPECT_EQ(First(r, 2, Level::kWarning), -1);
}

}  // namespace
}  // namespace p2cws::warn
