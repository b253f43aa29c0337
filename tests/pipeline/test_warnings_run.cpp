// Warnings in `p2cws run` on real footage: vtest.avi with its site and the scripted OBU car of
// sites/vtest-obu.jsonl (tools/make_vtest_obu.py), which drives the eastbound lane through
// crosswalk cw1 while people cross there (t = 11-15 s). And bad OBU report lines.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "common/tshark.h"
#include "core/geometry2d.h"
#include "pipeline/pipeline.h"
#include "site/site.h"

namespace p2cws::pipeline {
namespace {

const std::string kSrc = P2CWS_SOURCE_DIR;

std::vector<nlohmann::json> ReadJsonl(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) out.push_back(nlohmann::json::parse(line));
  return out;
}

// Points as a YAML flow list, [[x, y], ...].
std::string PointsYaml(const core::Polyline2d& l) {
  std::string out = "[";
  char buf[64];
  for (size_t i = 0; i < l.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s[%.4f, %.4f]", i ? ", " : "", l[i].x, l[i].y);
    out += buf;
  }
  return out + "]";
}

// vtest's eastbound lane (the scripted OBU car's; drawn from the image's left edge) extended
// 80 m back along its first segment: the OBU path's straight approach.
core::Polyline2d ExtendedDemoLane(const core::Polyline2d& drawn) {
  core::Polyline2d lane = drawn;
  const cv::Point2d tangent = (lane[1] - lane[0]) * (1 / cv::norm(lane[1] - lane[0]));
  lane.insert(lane.begin(), lane[0] - 80.0 * tangent);
  return lane;
}

// sites/vtest.yaml with its lane's `centerline_px:` line replaced by `lane_keys` ("" when the
// file no longer has that line).
std::string DemoSiteWithLane(const std::string& lane_keys) {
  std::ifstream in(kSrc + "/sites/vtest.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t pos = text.find("    centerline_px: ");  // the lane's (the only one)
  if (pos == std::string::npos) return "";
  text.replace(pos, text.find('\n', pos) - pos, lane_keys);
  return text;
}

cv::Point2d FootPx(const nlohmann::json& box) {
  return {box[0].get<double>() + 0.5 * box[2].get<double>(),
          box[1].get<double>() + box[3].get<double>()};
}

// The person track whose foot point is within 12 px of `px` in frame `frame` (-1: none).
int64_t TrackAt(const std::vector<nlohmann::json>& frames, size_t frame, const cv::Point2d& px) {
  for (const auto& t : frames.at(frame)["tracks"])
    if (t["class"] == "person" && cv::norm(FootPx(t["box"]) - px) < 12) return t["id"];
  return -1;
}

// Static objects (docs/TRACKING.md, "Static objects") on the real video: the litter bin at about
// (177, 277) px never gives a confident pose and does not move — static from 5 s (50 frames at
// 10 fps) after its track starts, and from then on in no `pedestrians` entry; the person who
// stands at about (390, 260) px from frame 30 to 150 and then walks away is a pedestrian in every
// frame it is matched.
void ExpectBinStaticAndStandingPersonNot(const std::vector<nlohmann::json>& frames) {
  const int64_t bin = TrackAt(frames, 20, {177, 277});
  ASSERT_GE(bin, 0) << "no track at the bin";
  int64_t first = -1, first_static = -1;
  for (const auto& f : frames) {
    const int64_t n = f["frame"];
    for (const auto& t : f["tracks"]) {
      if (t["id"] != bin) continue;
      if (first < 0) first = n;
      if (t["static"].get<bool>() && first_static < 0) first_static = n;
      if (first_static >= 0 && t["state"] != "removed") EXPECT_TRUE(t["static"].get<bool>()) << n;
    }
    for (const auto& p : f["pedestrians"])
      if (p["track_id"] == bin) EXPECT_TRUE(first_static < 0 || n < first_static) << n;
  }
  EXPECT_EQ(first_static, first + 50) << "bin track " << bin << " from frame " << first;
  const int64_t person = TrackAt(frames, 90, {390, 260});
  ASSERT_GE(person, 0) << "no track at the standing person";
  int matched = 0;
  for (size_t n = 30; n < 200; ++n) {
    for (const auto& t : frames[n]["tracks"]) {
      if (t["id"] != person || t["frames_since_update"] != 0) continue;
      ++matched;
      EXPECT_FALSE(t["static"].get<bool>()) << n;
      bool in_scene = false;
      for (const auto& p : frames[n]["pedestrians"]) in_scene = in_scene || p["track_id"] == person;
      EXPECT_TRUE(in_scene) << n;
    }
  }
  EXPECT_GE(matched, 150);  // standing (30-150) and walking away (151-199)
  // It walks: the foot point at frame 199 is far from where it stood.
  bool walked = false;
  for (const auto& t : frames[199]["tracks"])
    if (t["id"] == person) walked = cv::norm(FootPx(t["box"]) - cv::Point2d(390, 260)) > 100;
  EXPECT_TRUE(walked);
}

TEST(WarningsRun, ScriptedObuCarIsWarnedAboutRealPeopleOnTheCrosswalk) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_SHARED(testing::SharedData("pcnc/train"));
  P2CWS_REQUIRE_MODEL(DefaultIntentModel());
  const std::string out = ::testing::TempDir() + "/warnings_run";
  const auto r =
      testing::RunP2cws("run --site " + kSrc + "/sites/vtest.yaml --vehicle-reports " + kSrc +
                            "/sites/vtest-obu.jsonl --max-frames 230 --no-video "
                            "--pose-variant lite --pcap " +
                            out + "/v2x.pcap --out " + out,
                        true);
  ASSERT_EQ(r.status, 0) << r.out;
  const site::Site site = site::LoadSite(kSrc + "/sites/vtest.yaml");
  const auto events = ReadJsonl(out + "/events.jsonl");
  const auto frames = ReadJsonl(out + "/frames.jsonl");
  ASSERT_EQ(frames.size(), 230u);
  ExpectBinStaticAndStandingPersonNot(frames);
  // When each pedestrian id was tracked (frame times).
  std::map<int64_t, std::set<int64_t>> tracked_at;
  for (const auto& f : frames)
    for (const auto& p : f["pedestrians"])
      tracked_at[p["track_id"].get<int64_t>()].insert(f["t_us"].get<int64_t>());
  // A real person: tracked at the decision time or, while briefly occluded, within the
  // engine's lost_after_s (1 s) before it (the conflict is kept, then cancelled).
  auto tracked = [&](int64_t id, int64_t t) {
    const auto it = tracked_at.find(id);
    if (it == tracked_at.end()) return false;
    const auto f = it->second.upper_bound(t);
    return f != it->second.begin() && t - *std::prev(f) <= 1000000;
  };

  auto near_road = [&](const cv::Point2d& p) {
    double d = 1e9;
    for (const auto& rd : site.roads) d = std::min(d, core::DistancePointPolygon(p, rd.polygon_m));
    for (const auto& c : site.crosswalks)
      d = std::min(d, core::DistancePointPolygon(p, c.polygon_m));
    return d;
  };
  // Tentative pedestrians reach the scene stage only near a road or crosswalk (2 m), and they
  // are tentative tracks of that frame.
  int tentative_rows = 0;
  for (const auto& f : frames) {
    std::map<int64_t, std::string> state;
    for (const auto& t : f["tracks"]) state[t["id"].get<int64_t>()] = t["state"];
    for (const auto& p : f["pedestrians"]) {
      const int64_t id = p["track_id"];
      EXPECT_EQ(p["tentative"].get<bool>(), state[id] == "tentative") << f["frame"] << " " << id;
      if (!p["tentative"].get<bool>()) continue;
      ++tentative_rows;
      const cv::Point2d g(p["ground_m"][0].get<double>(), p["ground_m"][1].get<double>());
      EXPECT_LE(near_road(g), 2.0 + 1e-9) << f["frame"] << " " << id;
    }
  }
  EXPECT_GE(tentative_rows, 10);
  int on_crosswalk_warnings = 0;
  std::map<uint64_t, std::vector<std::string>> kinds;
  for (const auto& e : events) {
    const int64_t t = e["t_us"].get<int64_t>();
    kinds[e["conflict_id"].get<uint64_t>()].push_back(e["kind"].get<std::string>());
    // vtest has only parked vans: nothing before the OBU car's first report at 4 s.
    EXPECT_GE(t, 4000000) << e.dump();
    const std::string level = e["level"];
    // An unconfirmed pedestrian is never imminent (docs/WARNINGS.md, "Tentative pedestrians").
    if (e["tentative"].get<bool>()) EXPECT_NE(level, "imminent") << e.dump();
    if (level != "warning" && level != "imminent") continue;
    const cv::Point2d ped(e["pedestrian"]["position_m"][0].get<double>(),
                          e["pedestrian"]["position_m"][1].get<double>());
    // No warning about anyone away from the road.
    EXPECT_LE(near_road(ped), 1.0) << e.dump();
    EXPECT_TRUE(tracked(e["pedestrian"]["id"].get<int64_t>(), t)) << e.dump();
    if (e["crosswalk"] == "cw1" && e["vehicle"].value("label", "") == "obu-1" &&
        core::PointInPolygon(site.crosswalks[0].polygon_m, ped))
      ++on_crosswalk_warnings;
  }
  EXPECT_GE(on_crosswalk_warnings, 1);
  // Each conflict: one `new` first, updates, at most one `cancel`, last.
  for (const auto& [id, k] : kinds) {
    ASSERT_FALSE(k.empty());
    EXPECT_EQ(k.front(), "new") << id;
    EXPECT_EQ(std::count(k.begin(), k.end(), "new"), 1) << id;
    const auto cancels = std::count(k.begin(), k.end(), "cancel");
    EXPECT_LE(cancels, 1) << id;
    if (cancels) {
      EXPECT_EQ(k.back(), "cancel") << id;
    }
  }
  const auto summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["warnings"]["conflicts"].get<size_t>(), kinds.size());
  EXPECT_GE(summary["warnings"]["conflicts_by_max_level"]["warning"].get<int>() +
                summary["warnings"]["conflicts_by_max_level"]["imminent"].get<int>(),
            1);
  EXPECT_EQ(summary["warnings"]["vehicle_reports"]["file_lines_rejected"].get<int>(), 0);
  // The DENMs of the run: one actionID per conflict that reached warning level (advisories are
  // not broadcast), each cause 97; CPMs with the perceived pedestrians.
  if (testing::HaveTshark()) {
    const auto rows = testing::TsharkFields(out + "/v2x.pcap",
                                            {"its.messageID", "its.causeCode", "its.sequenceNumber",
                                             "denm.termination", "cpm.numberOfPerceivedObjects"});
    std::set<std::string> actions;
    int cpms = 0;
    for (const auto& row : rows) {
      if (row.at("its.messageID") == "1") {
        actions.insert(row.at("its.sequenceNumber"));
        if (row.at("denm.termination").empty()) {
          EXPECT_EQ(row.at("its.causeCode"), "97");
        }
      }
      if (row.at("its.messageID") == "14") ++cpms;
    }
    EXPECT_EQ(static_cast<int>(actions.size()),
              summary["warnings"]["conflicts_by_max_level"]["warning"].get<int>() +
                  summary["warnings"]["conflicts_by_max_level"]["imminent"].get<int>());
    EXPECT_GT(cpms, 100);  // 10 Hz for 23 s with people in view
  }
}

TEST(WarningsRun, BadObuLinesAreNamedAndSkipped) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "/bad_obu.jsonl")
      << R"({"id": "a", "t_s": 0.1, "x_m": -30, "y_m": 20, "speed_mps": 8, "heading_deg": 95})"
         "\n"
      << R"({"id": "a", "t_s": 0.2, "x_m": -29.2, "y_m": 20, "heading_deg": 95})"
         "\n"  // no speed
      << R"({"id": "a", "t_s": 0.3, "x_m": NaN, "y_m": 20, "speed_mps": 8, "heading_deg": 95})"
         "\n"
      << R"({"id": "b", "t_s": 0.3, "x_m": -20, "y_m": 20, "speed_mps": 200, "heading_deg": 95})"
         "\n"
      << R"({"id": "a", "t_s": 0.4, "x_m": -28.4, "y_m": 20, "speed_mps": 8, "heading_deg": 95})"
         "\n";
  const std::string out = dir + "/bad_obu_run";
  const auto r =
      testing::RunP2cws("run --site " + kSrc + "/sites/vtest.yaml --vehicle-reports " + dir +
                            "/bad_obu.jsonl --max-frames 6 --no-video --no-pose "
                            "--no-intent --out " +
                            out,
                        true);
  ASSERT_EQ(r.status, 0) << r.out;  // the rest is processed
  EXPECT_NE(r.out.find("bad_obu.jsonl:2:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad_obu.jsonl:3:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad_obu.jsonl:4:"), std::string::npos) << r.out;
  const auto summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["warnings"]["vehicle_reports"]["file_lines_rejected"].get<int>(), 3);
  EXPECT_EQ(summary["warnings"]["vehicle_reports"]["accepted"].get<int>(), 2);
  // --vehicle-reports without a ground plane is refused, naming why.
  std::ofstream(dir + "/flat.yaml") << "image_size_px: [768, 576]\n";
  const auto r2 = testing::RunP2cws("run --site " + dir + "/flat.yaml --vehicle-reports " + dir +
                                        "/bad_obu.jsonl --max-frames 1 --no-video --out " + out,
                                    true);
  EXPECT_EQ(r2.status, 2) << r2.out;
  EXPECT_NE(r2.out.find("ground_plane"), std::string::npos) << r2.out;
}

// `p2cws run --signals` on real footage: vtest's eastbound lane (the scripted OBU car's; drawn
// from the image's left edge, x >= -10.3 m) is extended 80 m back along its first segment (the
// OBU path's straight approach) and gets signal group 1 with a stop line across it at its drawn
// start, 10 m before the people it conflicts with (x >= 0). A replay holding group 1 green changes
// nothing; one holding it red predicts the car to stop at the line while it can (ITE: 1.0 s x v +
// v^2 / (2 x 3.0) = 19.9 m at its 8.33 m/s) — no conflict — and, as it does not slow, makes it a
// red-light runner from there on to the line.
TEST(WarningsRun, SignalsReplayRedStopsTheObuCarUntilItCannotThenARunner) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string dir = ::testing::TempDir() + "/signals_run";
  std::filesystem::create_directories(dir);
  const site::Site base = site::LoadSite(kSrc + "/sites/vtest.yaml");
  ASSERT_EQ(base.lanes.size(), 1u);
  ASSERT_GE(base.lanes[0].centerline_m.size(), 2u);
  const cv::Point2d start = base.lanes[0].centerline_m[0];
  const core::Polyline2d lane = ExtendedDemoLane(base.lanes[0].centerline_m);
  const cv::Point2d tangent = (start - lane[0]) * (1 / cv::norm(start - lane[0]));
  ASSERT_GT(tangent.x, 0.9);  // eastwards
  const cv::Point2d n(-tangent.y, tangent.x);
  const std::string text = DemoSiteWithLane("    centerline_m: " + PointsYaml(lane) +
                                            "\n    signal_group: 1\n    stop_line_m: " +
                                            PointsYaml({start + 1.75 * n, start - 1.75 * n}));
  ASSERT_FALSE(text.empty());
  std::ofstream(dir + "/site.yaml") << text;
  std::ofstream(dir + "/red.jsonl") << R"({"t_s": 0.0, "group": 1, "state": "red"})"
                                    << "\n";
  std::ofstream(dir + "/green.jsonl") << R"({"t_s": 0.0, "group": 1, "state": "green"})"
                                      << "\n";
  const double s_stop = core::ProjectOntoPolyline(lane, start).s;

  auto run = [&](const std::string& name, const std::string& signals) {
    const std::string out = dir + "/" + name;
    const auto r = testing::RunP2cws(
        "run --site " + dir + "/site.yaml --vehicle-reports " + kSrc +
            "/sites/vtest-obu.jsonl --max-frames 160 --no-video --no-pose --no-intent " +
            (signals.empty() ? "" : "--signals " + dir + "/" + signals + " ") + "--out " + out,
        true);
    EXPECT_EQ(r.status, 0) << r.out;
    std::vector<nlohmann::json> obu;
    for (const auto& e : ReadJsonl(out + "/events.jsonl"))
      if (e["vehicle"].value("label", "") == "obu-1") obu.push_back(e);
    return obu;
  };
  // Front bumper (4.5 m car) to the stop line, metres, at an event.
  auto to_line = [&](const nlohmann::json& e) {
    const cv::Point2d v(e["vehicle"]["position_m"][0].get<double>(),
                        e["vehicle"]["position_m"][1].get<double>());
    return s_stop - (core::ProjectOntoPolyline(lane, v).s + 2.25);
  };
  const auto plain = run("plain", "");
  const auto green = run("green", "green.jsonl");
  const auto red = run("red", "red.jsonl");
  ASSERT_FALSE(plain.empty());
  // Green: the same events as without signals.
  ASSERT_EQ(green.size(), plain.size());
  for (size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(green[i]["t_us"], plain[i]["t_us"]) << i;
    EXPECT_EQ(green[i]["level"], plain[i]["level"]) << i;
    EXPECT_EQ(green[i]["kind"], plain[i]["kind"]) << i;
    EXPECT_FALSE(green[i].contains("red_light_runner")) << i;
  }
  // Without the red the car conflicts from 40 m before the line (first event at 8.3 s).
  EXPECT_GT(to_line(plain.front()), 30.0) << plain.front().dump();
  // Red: nothing while it can stop, then a runner while it approaches the line.
  ASSERT_FALSE(red.empty());
  EXPECT_GT(red.front()["t_us"].get<int64_t>(), plain.front()["t_us"].get<int64_t>());
  EXPECT_TRUE(red.front().value("red_light_runner", false)) << red.front().dump();
  int runner = 0, past_line = 0;
  std::set<int64_t> runners;  // conflicts whose vehicle was a runner
  for (const auto& e : red) {
    const double d = to_line(e);
    EXPECT_LE(d, 19.9 + 1.0) << e.dump();  // ITE's distance (+ the estimate's slack)
    const int64_t id = e["conflict_id"].get<int64_t>();
    if (d > -0.5) {
      EXPECT_TRUE(e.value("red_light_runner", false)) << e.dump();
      ++runner;
      runners.insert(id);
    } else if (runners.count(id)) {
      // Past the line the same conflict keeps the flag (no signal ahead is not "not a runner").
      EXPECT_TRUE(e.value("red_light_runner", false)) << e.dump();
      ++past_line;
    }
  }
  EXPECT_GE(runner, 3);
  EXPECT_GT(past_line, 0);  // the car crosses the line while its conflicts go on
}

// The OBU report's "indicator" through `p2cws run --vehicle-reports` into the engine: vtest's
// eastbound lane (extended back as above) branches at its drawn end into straight on and a left
// turn (radius 10 m). The conflicts with the people at x >= 0 lie before the branch, on both
// hypotheses; without an indicator the more likely one decides (1/2 each, the straight one's
// conflict the earlier); with the reports saying "left" on every line the left one has
// 0.75 / (0.75 + 0.02) = 0.97 and straight on (0.03) is not assessed.
TEST(WarningsRun, TheObuReportsIndicatorDecidesTheManeuverAtABranch) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string dir = ::testing::TempDir() + "/indicator_run";
  std::filesystem::create_directories(dir);
  const site::Site base = site::LoadSite(kSrc + "/sites/vtest.yaml");
  ASSERT_EQ(base.lanes.size(), 1u);
  ASSERT_GE(base.lanes[0].centerline_m.size(), 2u);
  const core::Polyline2d lane = ExtendedDemoLane(base.lanes[0].centerline_m);
  const cv::Point2d end = lane.back();
  const cv::Point2d t = (end - lane[lane.size() - 2]) * (1 / cv::norm(end - lane[lane.size() - 2]));
  const cv::Point2d n(-t.y, t.x);  // left of the heading
  const double r = 10;
  core::Polyline2d left;
  for (int i = 0; i <= 15; ++i) {
    const double a = 1.5707963267948966 * i / 15;
    left.push_back(end + r * n + r * (-std::cos(a) * n + std::sin(a) * t));
  }
  left.push_back(left.back() + 30.0 * n);
  std::string text = DemoSiteWithLane("    centerline_m: " + PointsYaml(lane) +
                                      "\n    next: [eb-straight, eb-left]");
  ASSERT_FALSE(text.empty());
  const std::string width = "    width_m: 3.5\n";
  const size_t wpos = text.find(width, text.find("  - id: eastbound"));
  ASSERT_NE(wpos, std::string::npos);
  text.insert(wpos + width.size(),
              "  - id: eb-straight\n    centerline_m: " + PointsYaml({end, end + 30.0 * t}) +
                  "\n    width_m: 3.5\n  - id: eb-left\n    centerline_m: " + PointsYaml(left) +
                  "\n    width_m: 3.5\n");
  std::ofstream(dir + "/site.yaml") << text;
  {
    std::ifstream obu(kSrc + "/sites/vtest-obu.jsonl");
    std::ofstream with(dir + "/obu-left.jsonl");
    std::string line;
    while (std::getline(obu, line)) {
      ASSERT_EQ(line.back(), '}');
      line.insert(line.size() - 1, R"(, "indicator": "left")");
      with << line << "\n";
    }
  }
  auto run = [&](const std::string& name, const std::string& reports) {
    const std::string out = dir + "/" + name;
    const auto res =
        testing::RunP2cws("run --site " + dir + "/site.yaml --vehicle-reports " + reports +
                              " --max-frames 160 --no-video --no-pose --no-intent "
                              "--out " +
                              out,
                          true);
    EXPECT_EQ(res.status, 0) << res.out;
    std::vector<nlohmann::json> obu;
    for (const auto& e : ReadJsonl(out + "/events.jsonl"))
      if (e["vehicle"].value("label", "") == "obu-1" && e["kind"] != "cancel") obu.push_back(e);
    return obu;
  };
  const auto plain = run("plain", kSrc + "/sites/vtest-obu.jsonl");
  const auto shown = run("left", dir + "/obu-left.jsonl");
  ASSERT_FALSE(plain.empty());
  ASSERT_FALSE(shown.empty());
  // Without: 1/2 each, or 2/3 for the left while the filter sees a deceleration (x 2).
  int straight = 0;
  for (const auto& e : plain) {
    straight += e["maneuver"] == "straight";
    EXPECT_LE(e["maneuver_p"].get<double>(), 2 / 3.0 + 1e-6) << e.dump();
  }
  EXPECT_GE(straight, 1);
  // With: 0.75 / (0.75 + 0.02) = 0.974, or 1.5 / (1.5 + 0.02) = 0.987 with that deceleration.
  for (const auto& e : shown) {
    EXPECT_EQ(e["maneuver"], "left") << e.dump();
    EXPECT_GE(e["maneuver_p"].get<double>(), 0.75 / 0.77 - 1e-3) << e.dump();
    EXPECT_LE(e["maneuver_p"].get<double>(), 1.5 / 1.52 + 1e-3) << e.dump();
  }
}

}  // namespace
}  // namespace p2cws::pipeline
