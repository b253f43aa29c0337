// The scenario file loader (warn/scenario.h): what it reads, and the errors a user sees.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "warn/scenario.h"

namespace p2cws::warn {
namespace {

// A small valid scenario; tests replace one line of it.
const char* kValid = R"(name: minimal
description: a car and a pedestrian
rate_hz: 10
noise_m: 0.1
seed: 3
site:
  crosswalks: [{id: cw1, polygon_m: [[-2, -3.5], [2, -3.5], [2, 3.5], [-2, 3.5]]}]
  roads: [{id: road, polygon_m: [[-100, -3.5], [100, -3.5], [100, 3.5], [-100, 3.5]]}]
  lanes: [{id: east, centerline_m: [[-100, -1.75], [100, -1.75]], width_m: 3.5}]
pedestrians:
  - id: 1
    path: [[0, 0, -6], [5, 0, 1]]
    p_cross: [[0, 0.2], [2, 0.9]]
vehicles:
  - id: 4
    path: [[0, -60, -1.75], [6, 20, -1.75]]
    length_m: 5
expect:
  warn: true
  pedestrian: 1
  vehicle: 4
  by_s: 2.5
  conflict_s: 4.4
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

TEST(Scenario, ParsesEveryKey) {
  const Scenario s = ParseScenario(YAML::Load(kValid), "dir/s.yaml");
  EXPECT_EQ(s.name, "minimal");
  EXPECT_EQ(s.rate_hz, 10);
  EXPECT_EQ(s.noise_m, 0.1);
  EXPECT_EQ(s.seed, 3u);
  ASSERT_EQ(s.site.crosswalks.size(), 1u);
  EXPECT_EQ(s.site.crosswalks[0].polygon_m[2], cv::Point2d(2, 3.5));
  ASSERT_EQ(s.site.lanes.size(), 1u);
  EXPECT_EQ(s.site.lanes[0].width_m, 3.5);
  ASSERT_EQ(s.pedestrians.size(), 1u);
  EXPECT_EQ(s.pedestrians[0].path[1].position_m, cv::Point2d(0, 1));
  ASSERT_EQ(s.pedestrians[0].p_cross.size(), 2u);
  EXPECT_EQ(s.pedestrians[0].p_cross[1].second, 0.9);
  ASSERT_EQ(s.vehicles.size(), 1u);
  EXPECT_EQ(s.vehicles[0].id, 4);
  EXPECT_EQ(*s.vehicles[0].length_m, 5);
  EXPECT_FALSE(s.vehicles[0].width_m.has_value());
  EXPECT_TRUE(s.expect.warn);
  EXPECT_EQ(*s.expect.vehicle, 4);
  EXPECT_EQ(*s.expect.by_s, 2.5);
  EXPECT_EQ(*s.expect.conflict_s, 4.4);
  // Interpolation, and no observation outside the path's times.
  EXPECT_EQ(*PathPosition(s.pedestrians[0].path, 2.5), cv::Point2d(0, -2.5));
  EXPECT_FALSE(PathPosition(s.pedestrians[0].path, 5.01).has_value());
  EXPECT_FALSE(PathPosition(s.pedestrians[0].path, -0.01).has_value());
  // warn: false needs no pair.
  const Scenario n = ParseScenario(
      YAML::Load(Replace(
          Replace(Replace(Replace(kValid, "warn: true", "warn: false"), "  pedestrian: 1\n", ""),
                  "  vehicle: 4\n", ""),
          "  by_s: 2.5\n", "")),
      "n.yaml");
  EXPECT_FALSE(n.expect.warn);
}

TEST(Scenario, ErrorsNameTheFileTheKeyAndTheLine) {
  // A missing key.
  std::string e = Error(Replace(kValid, "rate_hz: 10\n", ""));
  EXPECT_NE(e.find("dir/s.yaml: (top level) (line 1): missing key 'rate_hz'"), std::string::npos)
      << e;
  e = Error(Replace(kValid, "  by_s: 2.5\n", ""));
  EXPECT_NE(e.find("dir/s.yaml: expect"), std::string::npos) << e;
  EXPECT_NE(e.find("missing key 'by_s'"), std::string::npos) << e;
  // An unknown key, at the top, in the site, in a list item.
  e = Error(Replace(kValid, "seed: 3", "sed: 3"));
  EXPECT_NE(e.find("dir/s.yaml: sed (line 5): unknown key (allowed: name, description"),
            std::string::npos)
      << e;
  e = Error(Replace(kValid, "  lanes:", "  lane:"));
  EXPECT_NE(e.find("site.lane (line 9): unknown key"), std::string::npos) << e;
  e = Error(Replace(kValid, "    length_m: 5", "    length: 5"));
  EXPECT_NE(e.find("vehicles[0].length (line 17): unknown key"), std::string::npos) << e;
  // A path whose time does not increase.
  e = Error(Replace(kValid, "[[0, 0, -6], [5, 0, 1]]", "[[0, 0, -6], [5, 0, -2], [5, 0, 1]]"));
  EXPECT_NE(e.find("dir/s.yaml: pedestrians[0].path[2] (line 12): time 5 s is not after the "
                   "previous point's 5 s"),
            std::string::npos)
      << e;
  // NaN.
  e = Error(Replace(kValid, "[[0, -60, -1.75]", "[[0, .nan, -1.75]"));
  EXPECT_NE(e.find("vehicles[0].path[0] (line 16): must be a finite number, got '.nan'"),
            std::string::npos)
      << e;
  // A speed of 200 m/s implied by the path (vehicle limit 70 m/s).
  e = Error(Replace(kValid, "[6, 20, -1.75]", "[0.4, 20, -1.75]"));
  EXPECT_NE(e.find("vehicles[0].path[1] (line 16): implies 200 m/s from the previous point "
                   "(more than 70 m/s)"),
            std::string::npos)
      << e;
  // A pedestrian at 14 m/s (limit 12 m/s).
  e = Error(Replace(kValid, "[5, 0, 1]", "[0.5, 0, 1]"));
  EXPECT_NE(e.find("pedestrians[0].path[1] (line 12): implies 14 m/s"), std::string::npos) << e;
  // Wrong types and values.
  e = Error(Replace(kValid, "rate_hz: 10", "rate_hz: fast"));
  EXPECT_NE(e.find("rate_hz (line 3): expected a number, got 'fast'"), std::string::npos) << e;
  e = Error(Replace(kValid, "[2, 0.9]", "[2, 1.9]"));
  EXPECT_NE(e.find("pedestrians[0].p_cross[1] (line 13): p must be in [0, 1]"), std::string::npos)
      << e;
  e = Error(Replace(kValid, "[[0, 0, -6], [5, 0, 1]]", "[[0, 0], [5, 0, 1]]"));
  EXPECT_NE(e.find("pedestrians[0].path[0] (line 12): expected [t_s, x_m, y_m]"), std::string::npos)
      << e;
  e = Error(Replace(kValid, "warn: true", "warn: maybe"));
  EXPECT_NE(e.find("expect.warn (line 19): expected true or false, got 'maybe'"), std::string::npos)
      << e;
  e = Error(Replace(kValid, "  vehicle: 4", "  vehicle: 5"));
  EXPECT_NE(e.find("expect.vehicle (line 21): no vehicle with id 5"), std::string::npos) << e;
  e = Error(Replace(kValid, "  - id: 4", "  - id: 1\n  - id: 4"));
  EXPECT_FALSE(e.empty());  // the inserted item has no path
  // Site geometry.
  e = Error(Replace(kValid, "[[-2, -3.5], [2, -3.5], [2, 3.5], [-2, 3.5]]",
                    "[[-2, -3.5], [2, 3.5], [2, -3.5], [-2, 3.5]]"));
  EXPECT_NE(e.find("dir/s.yaml: site.crosswalks[0].polygon_m ('cw1'): polygon is "
                   "self-intersecting"),
            std::string::npos)
      << e;
}

TEST(Scenario, LoadScenarioReadsAFileAndNamesIt) {
  const auto dir = std::filesystem::temp_directory_path() / "p2cws_warn_scenario";
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.yaml").string(), bad = (dir / "bad.yaml").string();
  std::ofstream(good) << kValid;
  std::ofstream(bad) << "name: [unclosed\n";
  EXPECT_EQ(LoadScenario(good).name, "minimal");
  EXPECT_EQ(LoadScenario(good).file, good);
  try {
    LoadScenario(bad);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ": YAML syntax error"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadScenario((dir / "missing.yaml").string()), core::Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace p2cws::warn
