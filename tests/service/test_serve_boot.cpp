// The control plane comes first (docs/SERVICE.md, "Start-up"): with a camera that is not there
// at boot, `p2cws serve` publishes its status (degraded, with the reason) and answers /healthz
// from the first second, stops on --run-for and on SIGTERM with exit 0 and the summary — under
// systemd's Restart=always an absent camera must not be a silent restart loop.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "common/mqtt_test_util.h"
#include "common/serve_process.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::MosquittoBroker;
using p2cws::testing::RecordingSubscriber;
using p2cws::testing::ServeProcess;
using p2cws::testing::WaitFor;

std::string AbsentCameraConfig(const std::string& name, int broker_port) {
  std::string cfg = ::testing::TempDir() + "/" + name + ".yaml";
  std::ofstream(cfg) << "rsu_id: " << name << "\n"
                     << "source: {uri: 'rtsp://127.0.0.1:9/absent', open_timeout_s: 1,"
                        " reconnect_delay_s: 0.5}\n"
                     << "pipeline: {enabled: false}\n"
                     << "mqtt: {host: 127.0.0.1, port: " << broker_port << ", status_period_s: 1}\n"
                     << "http: {enabled: false}\n"
                     << "status_period_s: 0.5\n"
                     << "state_dir: " << ::testing::TempDir() << "/" << name << "-state\n";
  return cfg;
}

json Summary(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return json::parse(ss.str(), nullptr, false);
}

TEST(ServeBoot, AbsentCameraIsDegradedWithTheReasonAndStopsOnRunFor) {
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/boot-a/status", "rec-boot-a");
  ServeProcess serve;
  const auto t0 = std::chrono::steady_clock::now();
  serve.Start(AbsentCameraConfig("boot-a", broker.port()), {}, "4");
  ASSERT_TRUE(WaitFor(
      [&] {
        for (const auto& m : sub.Messages())
          if (json::parse(m.payload).value("state", "") == "degraded") return true;
        return false;
      },
      10))
      << "no degraded status while the camera is absent";
  json degraded;
  for (const auto& m : sub.Messages()) {
    const json j = json::parse(m.payload);
    if (j.value("state", "") == "degraded") degraded = j;
  }
  EXPECT_NE(degraded["reasons"].dump().find("camera unavailable"), std::string::npos)
      << degraded.dump();
  EXPECT_NE(degraded["reasons"].dump().find("absent"), std::string::npos) << degraded.dump();
  EXPECT_EQ(serve.Signal(0), 0);  // --run-for 4: it ends by itself
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(took, 15.0);
  const json s = Summary(serve.out_path);
  ASSERT_TRUE(s.is_object()) << "no summary on stdout";
  EXPECT_EQ(s["stop_reason"], "run_for_s");
  EXPECT_EQ(s["frames"], 0);
}

TEST(ServeBoot, SigtermWhileTheCameraIsAbsentEndsWithTheSummary) {
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/boot-b/status", "rec-boot-b");
  ServeProcess serve;
  serve.Start(AbsentCameraConfig("boot-b", broker.port()));
  ASSERT_TRUE(WaitFor([&] { return !sub.Messages().empty(); }, 10));
  EXPECT_EQ(serve.Signal(SIGTERM), 0);
  const json s = Summary(serve.out_path);
  ASSERT_TRUE(s.is_object()) << "no summary on stdout";
  EXPECT_EQ(s["stop_reason"], "signal");
}

// A second instance with the same config (same rsu_id, same state_dir) is refused at once with
// exit 2, naming the PID of the one that runs; the first runs on unharmed.
TEST(ServeBoot, SecondInstanceIsRefusedNamingTheFirst) {
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/boot-c/status", "rec-boot-c");
  const std::string cfg = AbsentCameraConfig("boot-c", broker.port());
  ServeProcess first;
  first.Start(cfg);
  const pid_t first_pid = first.pid;
  ASSERT_TRUE(WaitFor([&] { return !sub.Messages().empty(); }, 10));
  ServeProcess second;
  second.Start(cfg, {}, "30", ".second");
  EXPECT_EQ(second.Signal(0), 2);
  std::ifstream err(second.err_path);
  std::stringstream ss;
  ss << err.rdbuf();
  EXPECT_NE(ss.str().find("another p2cws serve (PID " + std::to_string(first_pid) + ")"),
            std::string::npos)
      << ss.str();
  EXPECT_EQ(first.Signal(SIGTERM), 0);
}

}  // namespace
}  // namespace p2cws::service
