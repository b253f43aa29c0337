// Signals end to end in `p2cws serve` (docs/V2X.md "MAPEM / SPATEM in", docs/WARNINGS.md "Turns
// and signals"): a traffic-light controller signs SPATEMs that hold the demo site's eastbound lane
// (signal group 2, stop line just before the crosswalk) red; serve verifies them, feeds the state
// to the warning engine, and the scripted OBU car — 8.3 m/s, too close to the stop line to stop
// from the moment it is on the lane — is warned on MQTT as a red-light runner. An unsigned SPATEM
// that says green for the same group is sent between them and must change nothing.
//
// Without the signal state (the golden replay, the same site without signal_group) no warning
// has red_light_runner true: the flag can only come from the signed SPATEMs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "../v2x/mapem_samples.h"
#include "common/mqtt_test_util.h"
#include "common/serve_process.h"
#include "common/test_paths.h"
#include "core/paths.h"
#include "core/system.h"
#include "site/site.h"
#include "v2x/geonet.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"
#include "v2x/udp.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::MosquittoBroker;
using p2cws::testing::RecordingSubscriber;
using p2cws::testing::WaitFor;

// sites/vtest.yaml with the eastbound lane governed by signal group 2 and a stop line across it
// at image column 560 (1.8 m before the crosswalk's near edge).
std::string SignalledSite(const std::string& src, const std::string& out) {
  std::ifstream in(src + "/sites/vtest.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string lane = "    width_m: 3.5\n";
  const size_t at = s.find(lane, s.find("  - id: eastbound"));
  EXPECT_NE(at, std::string::npos);
  const site::Site base = site::LoadSite(src + "/sites/vtest.yaml");
  const cv::Point2d a = base.ground->ToM({560, 275}), b = base.ground->ToM({560, 300});
  std::ostringstream add;
  add << "    signal_group: 2\n    stop_line_m: [[" << a.x << ", " << a.y << "], [" << b.x << ", "
      << b.y << "]]\n";
  s.insert(at + lane.size(), add.str());
  std::ofstream(out) << s;
  return out;
}

TEST(ServeSignals, SignedRedSpatemMakesTheCarARedLightRunnerAndUnsignedGreenIsIgnored) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  namespace sec = v2x::sec;
  const std::string src = P2CWS_SOURCE_DIR;
  const std::string dir = testing::TempPath("serve-signals");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  sec::TestPkiOptions rsu, tlc;
  rsu.out_dir = dir + "/rsu";
  tlc.out_dir = dir + "/tlc";
  tlc.at_its_aids = {sec::kPsidSpatem, sec::kPsidMapem};
  sec::CreateTestPki(rsu);
  sec::CreateTestPki(tlc);
  const std::string site = SignalledSite(src, dir + "/site.yaml");

  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/sig/warnings", "rec-sig-warn");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  const uint16_t port = v2x::UdpReceiver("127.0.0.1", 0).port();
  const std::string cfg = dir + "/serve.yaml";
  std::ofstream(cfg) << "rsu_id: sig\n"
                     << "source: {uri: " << core::DemoVideo() << ", realtime: true}\n"
                     << "site: " << site << "\n"
                     << "pipeline: {config: " << site << "}\n"
                     << "vehicle_reports_file: " << src << "/sites/vtest-obu.jsonl\n"
                     << "http: {enabled: false}\n"
                     << "mqtt: {host: 127.0.0.1, port: " << broker.port() << "}\n"
                     << "runtime: {max_frames: 170}\n"
                     << "state_dir: " << dir << "/state\n"
                     << "v2x: {pcap: " << dir << "/out.pcap, clock: synchronised, "
                     << "spatem_listen_port: " << port << ", intersection_id: 12, security: "
                     << "{certificate: " << rsu.out_dir << "/at.cert, key: " << rsu.out_dir
                     << "/at.key, trust: [" << rsu.out_dir << "/root.cert, " << rsu.out_dir
                     << "/aa.cert, " << tlc.out_dir << "/root.cert, " << tlc.out_dir
                     << "/aa.cert]}}\n";

  // The controller: group 2 red (stop-and-remain), no timing; every 100 ms, signed, and an
  // unsigned green for the same group in between.
  auto cred = std::make_shared<const sec::Credentials>(
      sec::Credentials::Load(sec::SecurityFilesInDir(tlc.out_dir), core::UnixMicros(),
                             {sec::kPsidSpatem, sec::kPsidMapem}));
  sec::Its1609Signer signer(cred, {});
  v2x::Spatem red = v2x::testing::SampleSpatem();
  red.spat.intersections[0].moy.reset();
  red.spat.intersections[0].states[1].events[0].timing.reset();
  v2x::Spatem green = red;
  green.spat.intersections[0].states[1].events[0].event_state =
      v2x::MovementPhaseState::kProtectedMovementAllowed;
  auto framed = [](const v2x::Spatem& s) {
    return v2x::BuildShbBtpB(v2x::GnConfig{}, {}, 1, v2x::kBtpPortSpatem, v2x::EncodeSpatem(s),
                             v2x::kTrafficClassMapSpat, 1000);
  };
  std::atomic<bool> stop{false};
  std::thread controller([&] {
    v2x::UdpSender tx("127.0.0.1", port);
    while (!stop) {
      tx.Send(signer.Secure(v2x::PacketSigner::Message::kSpatem, core::UnixMicros(), framed(red)));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      tx.Send(framed(green));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  testing::ServeProcess serve;
  serve.Start(cfg);
  const int status = serve.Signal(0);  // 170 frames at the video's 10 fps: ~17 s
  stop = true;
  controller.join();
  ASSERT_EQ(status, 0) << serve.err_path;
  std::ifstream out(serve.out_path);
  const json summary = json::parse(out);
  const json& m = summary.at("mapem_spatem");
  EXPECT_GE(m.at("signature_verified").get<int>(), 100) << m.dump();
  EXPECT_GE(m.at("security_rejected").get<int>(), 100) << m.dump();  // the unsigned greens
  EXPECT_EQ(m.at("received"), m.at("signature_verified")) << m.dump();
  EXPECT_EQ(m.at("spatem_accepted"), m.at("signature_verified")) << m.dump();

  ASSERT_TRUE(WaitFor([&] { return !sub.Messages().empty(); }, 5));
  int runner = 0, obu = 0;
  for (const auto& msg : sub.Messages()) {
    const json w = json::parse(msg.payload);
    if (w.value("kind", "") == "cancel") continue;
    if (w.at("vehicle").at("id") != "obu-obu-1") continue;  // "obu-" + the report id
    ++obu;
    if (w.value("red_light_runner", false)) ++runner;
  }
  EXPECT_GT(obu, 0) << sub.Messages().size()
                    << " messages, the first: " << sub.Messages().front().payload;
  // Every warning about the car while it is on the signalled lane says so; with the unsigned
  // green let through it would say false.
  EXPECT_GT(runner, 0) << "no red-light-runner warning among " << obu;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace p2cws::service
