// `p2cws scenarios --pcap` and `p2cws run --pcap`: the DENMs and CPMs the RSU would send,
// decoded by tshark (an implementation nobody here wrote).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "common/tshark.h"
#include "core/paths.h"
#include "core/system.h"
#include "pipeline/pipeline.h"
#include "runner/v2x_publisher.h"
#include "v2x/pcap.h"
#include "v2x/security/ieee1609.h"
#include "v2x/security/pki.h"

namespace p2cws::runner {
using namespace p2cws::pipeline;  // NOLINT(google-build-using-namespace)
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

// The publisher signing (V2xOutOptions::security): a pedestrian in view for 2.5 s at 10 Hz gives
// CPMs signed by digest with the certificate once per second, and one more certificate right
// after certificate_request was raised (what serve's CAM thread does when a new station
// appears); the summary names the AT.
TEST(V2xOut, PublisherSignsCpmsWithTheCertificateOncePerSecondAndOnRequest) {
  const std::string dir = ::testing::TempDir() + "/v2x_pub_signed";
  v2x::sec::TestPkiOptions po;
  po.out_dir = dir + "/pki";
  const v2x::sec::TestPkiResult pki = v2x::sec::CreateTestPki(po);
  V2xOutOptions o;
  o.pcap = dir + "/out.pcap";
  o.origin = {48.137154, 11.576124, 520.0};
  o.utc_start_us = core::UnixMicros();  // inside the AT's validity
  o.security = SecurityFromDir(dir + "/pki");
  o.security.certificate_request = std::make_shared<std::atomic<bool>>(false);
  nlohmann::json stats;
  {
    V2xPublisher pub(o);
    core::PedestrianResult p;
    p.track_id = 1;
    p.ground_m = cv::Point2d{3, 4};
    for (int i = 0; i < 25; ++i) {
      if (i == 14) *o.security.certificate_request = true;
      p.t_us = i * 100000;
      pub.Tick(i * 100000, {}, {p}, {});
    }
    stats = pub.Stats();
  }
  EXPECT_EQ(stats["security"].get<std::string>().rfind("signed (AT " + v2x::sec::Hex(pki.at_id), 0),
            0u)
      << stats.dump();
  const auto records = v2x::ReadPcap(o.pcap);
  ASSERT_GE(records.size(), 20u);
  std::vector<size_t> with_certificate;
  for (size_t i = 0; i < records.size(); ++i) {
    const auto& f = records[i].frame;
    ASSERT_EQ(f[14] & 0x0F, 2) << i;  // GN basic header: secured
    const auto s = v2x::sec::ParseSignedData(f.data() + 18, f.size() - 18);
    EXPECT_EQ(s.header.psid, 639u);
    if (s.signer == v2x::sec::SignedData::Signer::kCertificate) with_certificate.push_back(i);
  }
  EXPECT_EQ(stats["signed"].get<size_t>(), records.size());
  EXPECT_EQ(stats["signed_with_certificate"].get<size_t>(), with_certificate.size());
  // CPMs every 100 ms from the first tick: the certificate at 0 and 1.0 s, on request at 1.4 s
  // (which restarts the 1 s period), then 2.4 s.
  ASSERT_GE(with_certificate.size(), 3u);
  EXPECT_EQ(with_certificate[0], 0u);
  EXPECT_EQ(records[with_certificate[1]].utc_us - records[0].utc_us, 1000000);
  EXPECT_EQ(records[with_certificate[2]].utc_us - records[0].utc_us, 1400000);
}

// `p2cws serve` with `v2x:` on the demo (offline, deterministic): the live pipeline's conflicts
// with the scripted OBU car go out as DENMs and its pedestrians as CPMs, exactly as many as the
// service counted, decoded by tshark. With `clock: unsynchronised` nothing at all is sent.
TEST(V2xOut, ServeSendsDenmsAndCpmsOfTheLivePipeline) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_SHARED(testing::SharedData("pcnc/train"));
  P2CWS_REQUIRE_MODEL(DefaultIntentModel());
  P2CWS_REQUIRE_TSHARK();
  const std::string dir = ::testing::TempDir();
  auto serve = [&](const std::string& name, const std::string& clock) {
    const std::string cfg = dir + "/" + name + ".yaml";
    std::ofstream(cfg) << "rsu_id: " << name << "\n"
                       << "source: {uri: demo}\n"  // offline: every frame, file time
                       << "site: " << kSrc << "/sites/vtest.yaml\n"
                       << "pipeline: {enabled: true, config: " << kSrc
                       << "/sites/vtest.yaml, pose_variant: lite}\n"
                       << "mqtt: {enabled: false}\nhttp: {enabled: false}\n"
                       << "vehicle_reports_file: " << kSrc << "/sites/vtest-obu.jsonl\n"
                       << "runtime: {max_frames: 140}\n"  // ends at 14 s, mid-conflict
                       << "v2x: {pcap: " << dir << "/" << name
                       << ".pcap, station_id: 77, clock: " << clock << "}\n";
    const auto r = testing::RunP2cws("serve --config " + cfg);
    EXPECT_EQ(r.status, 0) << r.out;
    return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
  };
  const nlohmann::json s = serve("serve-v2x", "synchronised");
  ASSERT_TRUE(s.contains("v2x")) << s.dump();
  const nlohmann::json& v = s["v2x"];
  EXPECT_EQ(v["suppressed_unsynchronised"].get<int>(), 0);
  EXPECT_EQ(v["encode_failures"].get<int>(), 0);
  const auto rows = testing::TsharkFields(
      dir + "/serve-v2x.pcap",
      {"its.messageID", "its.stationID", "its.causeCode", "its.subCauseCode", "its.sequenceNumber",
       "denm.termination", "cpm.numberOfPerceivedObjects", "_ws.malformed"});
  std::map<std::string, std::vector<bool>> actions;
  int denms = 0, cpms = 0;
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("_ws.malformed"), "");
    EXPECT_EQ(row.at("its.stationID"), "77");
    if (row.at("its.messageID") == "1") {
      ++denms;
      const bool term = !row.at("denm.termination").empty();
      if (!term) {
        EXPECT_EQ(row.at("its.causeCode"), "97");
        EXPECT_EQ(row.at("its.subCauseCode"), "4");
      }
      actions[row.at("its.sequenceNumber")].push_back(term);
    } else if (row.at("its.messageID") == "14") {
      ++cpms;
      EXPECT_GE(std::stoi(row.at("cpm.numberOfPerceivedObjects")), 1);
    }
  }
  // What the service says it sent is what is in the file.
  EXPECT_EQ(denms, v["denm_sent"].get<int>());
  EXPECT_EQ(cpms, v["cpm_sent"].get<int>());
  // The OBU car meets people on cw1 at t = 11-15 s (WarningsRun above): at least one conflict
  // reaches warning level and is broadcast, repeated at 10 Hz, starting with a non-termination.
  // The run stops at 14 s with conflicts still live: the service terminates them as it stops,
  // so every actionID ends with a termination (and not as a stale warning).
  ASSERT_GE(actions.size(), 1u);
  for (const auto& [seq, terms] : actions) {
    EXPECT_FALSE(terms.front()) << "actionID " << seq;
    EXPECT_GE(terms.size(), 2u) << "actionID " << seq << " was not repeated";
    EXPECT_TRUE(terms.back()) << "actionID " << seq << " left live at shutdown";
  }
  EXPECT_GE(v["terminated_at_shutdown"].get<int>(), 1);
  EXPECT_GE(cpms, 130);  // 10 Hz over 140 frames of 10 fps, people in view (here: all 140)
  // The same run on a clock not marked synchronised: nothing on the air, all of it counted.
  const nlohmann::json u = serve("serve-v2x-unsync", "unsynchronised");
  ASSERT_TRUE(u.contains("v2x")) << u.dump();
  EXPECT_EQ(u["v2x"]["denm_sent"].get<int>(), 0);
  EXPECT_EQ(u["v2x"]["cpm_sent"].get<int>(), 0);
  EXPECT_EQ(u["v2x"]["suppressed_unsynchronised"].get<int>(), denms + cpms);
  EXPECT_TRUE(testing::TsharkFields(dir + "/serve-v2x-unsync.pcap", {"its.messageID"}).empty());
}

}  // namespace
}  // namespace p2cws::runner
