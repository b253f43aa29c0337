// `p2cws scenarios --pcap` and `p2cws run --pcap`: the DENMs and CPMs the RSU would send,
// decoded by tshark (an implementation nobody here wrote).
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/run_cli.h"
#include "common/tshark.h"

namespace p2cws::service {
namespace {

const std::string kSrc = P2CWS_SOURCE_DIR;

TEST(V2xOut, ScenarioBenchDenmsAndCpmsDecodeInTshark) {
  P2CWS_REQUIRE_TSHARK();
  const std::string pcap = ::testing::TempDir() + "/scenarios.pcap";
  const auto r = testing::RunP2cws("scenarios --dir " + kSrc + "/tests/scenarios --json --pcap " +
                                   pcap + " --origin 48.137154 11.576124 520 --station-id 42");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto bench = nlohmann::json::parse(r.out);
  int warn_true = 0;
  for (const auto& s : bench["scenarios"]) warn_true += s["expect"]["warn"].get<bool>();
  const auto rows = testing::TsharkFields(
      pcap, {"its.messageID", "its.stationID", "its.causeCode", "its.subCauseCode",
             "its.originatingStationID", "its.sequenceNumber", "denm.termination",
             "denm.validityDuration", "cpm.numberOfPerceivedObjects", "_ws.malformed"});
  ASSERT_FALSE(rows.empty()) << "tshark read nothing from " << pcap;
  std::map<std::string, std::vector<bool>> action_terminations;  // sequence number -> per DENM
  int cpms = 0;
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("_ws.malformed"), "");
    EXPECT_EQ(row.at("its.stationID"), "42");
    if (row.at("its.messageID") == "1") {  // DENM
      EXPECT_EQ(row.at("its.originatingStationID"), "42");
      const bool term = !row.at("denm.termination").empty();
      if (!term) {
        EXPECT_EQ(row.at("its.causeCode"), "97");  // collisionRisk
        EXPECT_EQ(row.at("its.subCauseCode"), "4");
        EXPECT_EQ(row.at("denm.validityDuration"), "2");
      }
      action_terminations[row.at("its.sequenceNumber")].push_back(term);
    } else if (row.at("its.messageID") == "14") {  // CPM
      ++cpms;
      EXPECT_GE(std::stoi(row.at("cpm.numberOfPerceivedObjects")), 1);
    }
  }
  // Every scenario that must warn raises at least one conflict at warning level: a DENM
  // actionID each; every actionID ends with its termination (the bench plays past the end).
  EXPECT_GE(static_cast<int>(action_terminations.size()), warn_true);
  for (const auto& [seq, terms] : action_terminations) {
    ASSERT_FALSE(terms.empty());
    EXPECT_FALSE(terms.front()) << "actionID " << seq << " starts with a termination";
    EXPECT_TRUE(terms.back()) << "actionID " << seq << " never terminated";
  }
  EXPECT_GT(cpms, 100);  // 10 Hz over every scenario with a pedestrian in view
}

}  // namespace
}  // namespace p2cws::service
