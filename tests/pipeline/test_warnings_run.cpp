// Warnings in `p2cws run` on real footage: vtest.avi with its site and the scripted OBU car of
// sites/vtest-obu.jsonl (tools/make_vtest_obu.py), which drives the eastbound lane through
// crosswalk cw1 while people cross there (t = 11-15 s). And bad OBU report lines.
#include <gtest/gtest.h>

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
  int on_crosswalk_warnings = 0;
  std::map<uint64_t, std::vector<std::string>> kinds;
  for (const auto& e : events) {
    const int64_t t = e["t_us"].get<int64_t>();
    kinds[e["conflict_id"].get<uint64_t>()].push_back(e["kind"].get<std::string>());
    // vtest has only parked vans: nothing before the OBU car's first report at 4 s.
    EXPECT_GE(t, 4000000) << e.dump();
    const std::string level = e["level"];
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

}  // namespace
}  // namespace p2cws::pipeline
