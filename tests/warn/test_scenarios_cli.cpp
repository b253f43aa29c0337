// `p2cws scenarios` as a user runs it: the --json shape of docs/WARNINGS.md against the golden
// output (scenarios_golden.json, written from this command and checked by hand against the files'
// derivations), the table, and exit status 2 with the file and key named for a bad file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "common/run_cli.h"

namespace p2cws {
namespace {

const std::string kSource = P2CWS_SOURCE_DIR;

TEST(ScenariosCli, JsonMatchesTheIssuesShapeAndTheGolden) {
  const testing::CliResult r =
      testing::RunP2cws("scenarios --dir " + kSource + "/tests/scenarios --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  std::ifstream in(kSource + "/tests/warn/scenarios_golden.json");
  ASSERT_TRUE(in) << "golden missing";
  const auto golden = nlohmann::json::parse(in);

  // Shape: {"scenarios": [{"file", "name", "pass", "first_warning": [{"pedestrian", "vehicle",
  // "level", "t_s"}]}], "sensitivity", "specificity", "median_lead_s"}.
  ASSERT_TRUE(j.at("scenarios").is_array());
  std::map<std::string, nlohmann::json> by_file;
  for (const auto& s : j["scenarios"]) {
    ASSERT_TRUE(s.at("file").is_string());
    ASSERT_TRUE(s.at("name").is_string());
    ASSERT_TRUE(s.at("pass").is_boolean());
    ASSERT_TRUE(s.at("first_warning").is_array());
    for (const auto& f : s["first_warning"]) {
      ASSERT_TRUE(f.at("pedestrian").is_number_integer());
      ASSERT_TRUE(f.at("vehicle").is_number_integer());
      const std::string level = f.at("level");
      EXPECT_TRUE(level == "advisory" || level == "warning" || level == "imminent") << level;
      ASSERT_TRUE(f.at("t_s").is_number());
    }
    by_file[s["file"]] = s;
  }
  EXPECT_EQ(j.at("sensitivity"), 1.0);
  EXPECT_EQ(j.at("specificity"), 1.0);
  EXPECT_NEAR(j.at("median_lead_s").get<double>(), golden.at("median_lead_s").get<double>(),
              1 / 15.0);

  // Every golden scenario, with its first warnings to within one tick (1/15 s).
  for (const auto& g : golden.at("scenarios")) {
    const std::string file = g.at("file");
    ASSERT_TRUE(by_file.count(file)) << file;
    const auto& s = by_file[file];
    EXPECT_EQ(s["name"], g["name"]) << file;
    EXPECT_EQ(s["pass"], g["pass"]) << file;
    ASSERT_EQ(s["first_warning"].size(), g["first_warning"].size()) << file;
    for (size_t i = 0; i < g["first_warning"].size(); ++i) {
      const auto &a = s["first_warning"][i], &b = g["first_warning"][i];
      EXPECT_EQ(a["pedestrian"], b["pedestrian"]) << file;
      EXPECT_EQ(a["vehicle"], b["vehicle"]) << file;
      EXPECT_EQ(a["level"], b["level"]) << file;
      EXPECT_NEAR(a["t_s"].get<double>(), b["t_s"].get<double>(), 1 / 15.0 + 1e-6) << file;
    }
  }
  // A few values by hand (from the files' descriptions).
  const auto& cpna = by_file["cpna25_50kmh.yaml"];
  EXPECT_EQ(cpna["first_warning"][1]["level"], "warning");
  EXPECT_NEAR(cpna["first_warning"][1]["t_s"].get<double>(), 4.2, 1e-6);
  EXPECT_TRUE(by_file["yielding_car_50kmh.yaml"]["pass"].get<bool>());
  EXPECT_EQ(by_file["yielding_car_50kmh.yaml"]["first_warning"].size(), 1u);  // advisory only
}

TEST(ScenariosCli, TableAndErrors) {
  const auto dir = std::filesystem::temp_directory_path() / "p2cws_scenarios_cli";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kSource + "/tests/scenarios/cpna25_20kmh.yaml", dir / "a.yaml");
  std::ofstream(dir / "b.yaml") << "name: broken\nrate_hz: 15\nsite: {}\npedestrians: []\n"
                                   "vehicles: []\nexpect: {warn: false}\nspeed: 3\n";
  const testing::CliResult r = testing::RunP2cws("scenarios --dir " + dir.string(), true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("a.yaml"), std::string::npos) << r.out;  // the good one still ran
  EXPECT_NE(r.out.find("advisory>warning>imminent   pass"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("b.yaml: speed (line 7): unknown key"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL (error)"), std::string::npos) << r.out;
  // Still one JSON object on stdout with --json.
  const testing::CliResult js = testing::RunP2cws("scenarios --dir " + dir.string() + " --json");
  EXPECT_EQ(js.status, 2);
  const auto j = nlohmann::json::parse(js.out);
  EXPECT_EQ(j["scenarios"].size(), 2u);
  EXPECT_NE(j["scenarios"][1]["error"].get<std::string>().find("unknown key"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace p2cws
