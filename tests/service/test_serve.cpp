// `p2cws serve` as a process against a real mosquitto: a scripted run's warnings arrive with
// the expected payloads, OBU reports are validated, the retained status is online while it runs;
// SIGTERM cancels the active warning and leaves "offline / shutdown"; SIGKILL leaves the last
// will "offline / connection lost". Pipeline off (no models needed), demo video as the camera.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "../v2x/mapem_samples.h"
#include "../v2x/v2x_samples.h"
#include "common/mqtt_test_util.h"
#include "common/rtsp_test_util.h"
#include "common/run_cli.h"
#include "core/paths.h"
#include "site/site.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"
#include "v2x/udp.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::MosquittoBroker;
using p2cws::testing::RecordingSubscriber;
using p2cws::testing::WaitFor;

struct ServeProcess {
  pid_t pid = -1;
  std::string out_path;
  ~ServeProcess() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  void Start(const std::string& config, const std::vector<std::string>& env = {}) {
    out_path = config + ".out";
    pid = fork();
    if (pid == 0) {
      for (const auto& e : env) putenv(const_cast<char*>(e.c_str()));
      freopen(out_path.c_str(), "w", stdout);
      freopen((config + ".err").c_str(), "w", stderr);
      execl(std::getenv("P2CWS_BIN"), "p2cws", "serve", "--config", config.c_str(), "--run-for",
            "60", static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  int Signal(int sig) {
    kill(pid, sig);
    int st = 0;
    waitpid(pid, &st, 0);
    pid = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
  }
};

std::string WriteConfig(int port, const std::string& name) {
  const std::string dir = ::testing::TempDir();
  const std::string warn = dir + "/" + name + "-warn.jsonl";
  std::ofstream w(warn);
  w << R"({"t_s":0.2,"conflict_id":"cw1-p4-v8","kind":"new","level":"warning","crosswalk_id":"cw1","pedestrian_id":4,"pedestrian_m":[2.0,-1.5],"vehicle_id":"obu-8","vehicle_m":[-25.0,1.75],"conflict_in_s":2.8,"conflict_point_m":[2.0,1.75],"time_to_conflict_s":2.7,"p_crossing":0.77})"
    << "\n";
  for (int i = 1; i <= 100; ++i) {  // re-issued at 5 Hz, escalating after 1 s
    w << R"({"t_s":)" << 0.2 + 0.2 * i << R"(,"conflict_id":"cw1-p4-v8","kind":"update","level":")"
      << (i >= 5 ? "imminent" : "warning")
      << R"(","crosswalk_id":"cw1","pedestrian_id":4,"vehicle_id":"obu-8","time_to_conflict_s":)"
      << 2.7 - 0.1 * i << R"(,"p_crossing":0.8})"
      << "\n";
  }
  std::string cfg = dir + "/" + name + ".yaml";
  std::ofstream(cfg) << "rsu_id: " << name << "\n"
                     << "source: {uri: demo, loop: true, realtime: true}\n"
                     << "pipeline: {enabled: false}\n"
                     << "mqtt: {host: 127.0.0.1, port: " << port << ", status_period_s: 1}\n"
                     << "http: {enabled: false}\n"
                     << "scripted_warnings: " << warn << "\n";
  return cfg;
}

std::vector<json> OnTopic(RecordingSubscriber& s, const std::string& topic) {
  std::vector<json> out;
  for (const auto& m : s.Messages()) {
    if (m.topic == topic) out.push_back(json::parse(m.payload));
  }
  return out;
}

TEST(Serve, ScriptedRunOnTheBrokerAndCleanShutdown) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/serve-a/#", "rec-a");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  ServeProcess serve;
  serve.Start(WriteConfig(broker.port(), "serve-a"));
  ASSERT_TRUE(WaitFor([&] { return OnTopic(sub, "p2cws/serve-a/warnings").size() >= 8; }, 20));
  // OBU reports: one good (UNIX time now, the service's receiver clock), one implausible.
  const double now_s = static_cast<double>(p2cws::testing::NowUnixMs()) / 1000.0;
  sub.Publish("p2cws/serve-a/vehicle_reports", json{{"id", "obu-8"},
                                                    {"t_s", now_s},
                                                    {"x_m", -25.0},
                                                    {"y_m", 1.75},
                                                    {"speed_mps", 11.0},
                                                    {"heading_deg", 90.0}}
                                                   .dump());
  sub.Publish("p2cws/serve-a/vehicle_reports", R"({"id":"x","t_s":1,"x_m":0})");
  ASSERT_TRUE(WaitFor(
      [&] {
        for (const auto& o : OnTopic(sub, "p2cws/serve-a/objects")) {
          for (const auto& v : o["vehicles"]) {
            if (v["id"] == "obu-obu-8") return true;
          }
        }
        return false;
      },
      5))
      << "the accepted OBU vehicle is in the object list";
  const auto status = OnTopic(sub, "p2cws/serve-a/status");
  ASSERT_FALSE(status.empty());
  EXPECT_EQ(status.back()["state"], "online");
  EXPECT_EQ(status.back()["camera_state"], "ok");

  EXPECT_EQ(serve.Signal(SIGTERM), 0);
  const auto w = OnTopic(sub, "p2cws/serve-a/warnings");
  ASSERT_GE(w.size(), 9u);
  EXPECT_EQ(w[0]["kind"], "new");
  EXPECT_EQ(w[0]["seq"], 0);
  EXPECT_EQ(w[0]["level"], "warning");
  EXPECT_EQ(w[0]["pedestrian"]["id"], 4);
  EXPECT_EQ(w[0]["pedestrian"]["position_m"], json::array({2.0, -1.5}));
  EXPECT_EQ(w[0]["vehicle"]["id"], "obu-8");
  EXPECT_EQ(w[0]["conflict"]["point_m"], json::array({2.0, 1.75}));
  EXPECT_DOUBLE_EQ(w[0]["p_crossing"].get<double>(), 0.77);
  EXPECT_EQ(w[0]["observation_t_us"], 200000);  // the frame at t = 0.2 s of the 10 fps video
  int news = 0;
  for (size_t i = 1; i < w.size(); ++i) {
    EXPECT_GT(w[i]["seq"].get<int>(), w[i - 1]["seq"].get<int>());
    news += w[i]["kind"] == "new";
  }
  EXPECT_EQ(news, 0);
  EXPECT_EQ(w[5]["level"], "imminent");
  EXPECT_EQ(w.back()["kind"], "cancel");  // SIGTERM cancels the active conflict
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(OnTopic(sub, "p2cws/serve-a/status").back()["state"], "offline");
  EXPECT_EQ(OnTopic(sub, "p2cws/serve-a/status").back()["reason"], "shutdown");
  std::ifstream out(serve.out_path);
  const json summary = json::parse(out);
  EXPECT_EQ(summary["stop_reason"], "signal");
  EXPECT_EQ(summary["vehicle_reports"]["accepted"], 1);
  EXPECT_EQ(summary["vehicle_reports"]["rejected"], 1);
}

TEST(Serve, KilledProcessLeavesTheLastWill) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/serve-b/status", "rec-b");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  ServeProcess serve;
  serve.Start(WriteConfig(broker.port(), "serve-b"));
  ASSERT_TRUE(WaitFor([&] { return !OnTopic(sub, "p2cws/serve-b/status").empty(); }, 20));
  EXPECT_EQ(OnTopic(sub, "p2cws/serve-b/status").back()["state"], "online");
  serve.Signal(SIGKILL);
  ASSERT_TRUE(WaitFor(
      [&] { return OnTopic(sub, "p2cws/serve-b/status").back()["state"] == "offline"; }, 15));
  EXPECT_EQ(OnTopic(sub, "p2cws/serve-b/status").back()["reason"], "connection lost");
}

TEST(Serve, ConfigErrorsNameFileAndKeyAndExit2) {
  const std::string dir = ::testing::TempDir();
  struct Case {
    std::string yaml, expect;
  };
  for (const Case& c : std::vector<Case>{
           {"source: {uri: demo}\nmqtt: {hots: 127.0.0.1}\n", "mqtt.hots: unknown key"},
           {"rsu_id: a/b\nsource: {uri: demo}\n", "rsu_id: must be non-empty without '/'"},
           {"pipeline: {enabled: false}\n", "source: is required"},
           {"source: {uri: demo, read_timeout_s: -1}\n", "source.read_timeout_s: must be > 0"},
           {"source: {uri: demo}\nhttp: {port: [1]}\n", "http.port: has the wrong type"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, clock: gps}\n",
            "v2x.clock: must be synchronised or unsynchronised"},
           {"source: {uri: demo}\nv2x: {station_id: 5}\n", "v2x.forward_host: give forward_host"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, cam_listen_port: 70000}\n",
            "v2x.cam_listen_port: must be in [0, 65535]"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, spatem_listen_port: -1}\n",
            "v2x.spatem_listen_port: must be in [0, 65535]"},
           {"source: {uri: demo}\nruntime: {pipeline_threads: 3}\n",
            "runtime.pipeline_threads: must be 1 or 2"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, security: {dir: p, key: k}}\n",
            "v2x.security.dir: give dir or certificate/key/trust, not both"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, security: {certificate: a.cert}}\n",
            "v2x.security.key: is required"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, security: {certificate: a, key: b}}\n",
            "v2x.security.trust: is required"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, security: {dir: p, pin: 1}}\n",
            "v2x.security.pin: unknown key"},
           {"source: {uri: demo}\nv2x: {pcap: a.pcap, require_signed: true}\n",
            "v2x.require_signed: needs v2x.security"},
       }) {
    const std::string cfg = dir + "/bad-serve.yaml";
    std::ofstream(cfg) << c.yaml;
    const auto r = p2cws::testing::RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
    EXPECT_EQ(r.status, 2) << c.yaml << r.out;
    EXPECT_NE(r.out.find(cfg + ": " + c.expect), std::string::npos) << c.yaml << r.out;
  }
  // Credentials are checked at start, before the camera: a key others can read, an AT whose
  // issuer is not in the trust list. Exit 2, the file named, never the key's contents.
  v2x::sec::TestPkiOptions po;
  po.out_dir = dir + "/bad-pki";
  v2x::sec::CreateTestPki(po);
  const std::string site = std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml";
  const std::string cfg = dir + "/bad-sec.yaml";
  ::chmod((po.out_dir + "/at.key").c_str(), 0644);
  std::ofstream(cfg) << "source: {uri: demo}\nsite: " << site << "\nv2x: {pcap: " << dir
                     << "/x.pcap, security: {dir: " << po.out_dir << "}}\n";
  auto r = p2cws::testing::RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(po.out_dir + "/at.key: the private key is accessible to other users"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("PRIVATE KEY"), std::string::npos) << r.out;
  ::chmod((po.out_dir + "/at.key").c_str(), 0600);
  std::ofstream(cfg) << "source: {uri: demo}\nsite: " << site << "\nv2x: {pcap: " << dir
                     << "/x.pcap, security: {certificate: " << po.out_dir
                     << "/at.cert, key: " << po.out_dir << "/at.key, trust: [" << po.out_dir
                     << "/root.cert]}}\n";
  r = p2cws::testing::RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(po.out_dir + "/at.cert: its issuer"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("is not in the trust list"), std::string::npos) << r.out;
}

// The systemd notify protocol, received on our own socket: READY once frames flow, WATCHDOG=1
// only while frames are processed (not while the camera is down), STOPPING on SIGTERM.
class NotifySocket {
 public:
  NotifySocket() {
    path_ = ::testing::TempDir() + "/notify-" + std::to_string(getpid()) + ".sock";
    unlink(path_.c_str());
    fd_ = socket(AF_UNIX, SOCK_DGRAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path_.c_str());
    (void)bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    timeval tv{0, 100000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    thread_ = std::thread([this] {
      char buf[4096];
      while (!stop_) {
        const ssize_t n = recv(fd_, buf, sizeof buf, 0);
        if (n <= 0) continue;
        std::lock_guard<std::mutex> lock(mu_);
        messages_.emplace_back(buf, n);
      }
    });
  }
  ~NotifySocket() {
    stop_ = true;
    thread_.join();
    close(fd_);
    unlink(path_.c_str());
  }
  int Count(const std::string& what) {
    std::lock_guard<std::mutex> lock(mu_);
    int n = 0;
    for (const auto& m : messages_) n += m.find(what) != std::string::npos;
    return n;
  }
  std::string Last(const std::string& prefix) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = messages_.rbegin(); it != messages_.rend(); ++it) {
      if (it->rfind(prefix, 0) == 0) return *it;
    }
    return "";
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex mu_;
  std::vector<std::string> messages_;
};

TEST(Serve, WatchdogOnlyWhileFramesProgress) {
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  if (!p2cws::testing::HaveRtspServerDeps()) GTEST_SKIP() << "RTSP test server deps missing";
  p2cws::testing::RtspServer camera;
  ASSERT_TRUE(camera.Start());
  NotifySocket notify;
  const std::string cfg = ::testing::TempDir() + "/serve-wd.yaml";
  std::ofstream(cfg)
      << "rsu_id: serve-wd\n"
      << "source: {uri: '" << camera.Uri()
      << "', reconnect_delay_s: 0.2, reconnect_max_delay_s: 0.5, read_timeout_s: 1}\n"
      << "pipeline: {enabled: false}\nhttp: {enabled: false}\n"
      << "watchdog_progress_s: 1\nstatus_period_s: 0.2\n";
  ServeProcess serve;
  serve.Start(cfg, {"NOTIFY_SOCKET=" + notify.path(), "WATCHDOG_USEC=400000"});
  ASSERT_TRUE(WaitFor([&] { return notify.Count("READY=1") == 1; }, 20));
  ASSERT_TRUE(WaitFor([&] { return notify.Count("WATCHDOG=1") >= 4; }, 5));
  camera.Kill();
  // Once no frame was processed for watchdog_progress_s the watchdog is starved...
  ASSERT_TRUE(
      WaitFor([&] { return notify.Last("STATUS=").find("reconnecting") != std::string::npos; }, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  const int before = notify.Count("WATCHDOG=1");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(notify.Count("WATCHDOG=1"), before) << "watchdog fed while the camera is down";
  // ... and fed again once frames flow.
  ASSERT_TRUE(camera.Start());
  EXPECT_TRUE(WaitFor([&] { return notify.Count("WATCHDOG=1") >= before + 3; }, 15));
  EXPECT_EQ(notify.Count("READY=1"), 1);
  EXPECT_EQ(serve.Signal(SIGTERM), 0);
  EXPECT_EQ(notify.Count("STOPPING=1"), 1);
}

// A free loopback UDP port (bound, read back, released).
int FreeUdpPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  (void)bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  close(fd);
  return ntohs(a.sin_port);
}

// CAMs over UDP (GeoNetworking + BTP-B, port 2001) from a car on the site become vehicle
// reports: the car appears in the MQTT object list at the position its CAM gave (through the
// site's WGS84 reference), a garbage datagram is rejected and counted, and the counts in the
// summary add up (every accepted CAM is one accepted vehicle report).
TEST(Serve, CamsOverUdpBecomeVehiclesOnTheObjectList) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  const std::string src = P2CWS_SOURCE_DIR;
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/serve-cam/#", "rec-cam");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  const int cam_port = FreeUdpPort();
  const std::string dir = ::testing::TempDir();
  const std::string cfg = dir + "/serve-cam.yaml";
  std::ofstream(cfg) << "rsu_id: serve-cam\n"
                     << "source: {uri: demo, loop: true, realtime: true}\n"
                     << "site: " << src << "/sites/vtest.yaml\n"
                     << "pipeline: {enabled: false}\nhttp: {enabled: false}\n"
                     << "mqtt: {host: 127.0.0.1, port: " << broker.port() << "}\n"
                     << "v2x: {pcap: " << dir << "/serve-cam.pcap, clock: synchronised, "
                     << "cam_listen_port: " << cam_port << "}\n";
  ServeProcess serve;
  serve.Start(cfg);
  const site::Site site = site::LoadSite(src + "/sites/vtest.yaml");
  ASSERT_TRUE(site.reference.has_value());
  const core::LocalTangentPlane plane(*site.reference);
  v2x::UdpSender tx("127.0.0.1", static_cast<uint16_t>(cam_port));
  // A car eastbound at 10 m/s along y = 1.75 m, one CAM per 100 ms, generated now.
  cv::Point2d last_sent;
  auto send_cam = [&](int k) {
    const int64_t now_us = p2cws::testing::NowUnixMs() * 1000;
    last_sent = {-40.0 + 1.0 * k, 1.75};
    const core::GeoPosition g = plane.ToGeo(last_sent);
    const v2x::Cam cam = v2x::testing::PassengerCarCam(
        1001, now_us, static_cast<int32_t>(std::lround(g.lat_deg * 1e7)),
        static_cast<int32_t>(std::lround(g.lon_deg * 1e7)), 1000, 900);
    tx.Send(v2x::testing::CamDatagram(cam, now_us));
  };
  auto seen = [&]() -> std::optional<json> {  // the car in the newest list that has it
    std::optional<json> last;
    for (const auto& o : OnTopic(sub, "p2cws/serve-cam/objects"))
      for (const auto& v : o["vehicles"])
        if (v["id"] == "obu-its-1001") last = v;
    return last;
  };
  int k = 0;
  // Until the service listens (start-up takes a moment) and its object list shows the car.
  while (!seen() && k < 100) {
    send_cam(k++);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(seen().has_value()) << "no CAM vehicle on the object list after " << k << " CAMs";
  for (int i = 0; i < 5; ++i, ++k) {
    send_cam(k);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const std::vector<uint8_t> garbage(40, 0xAB);
  tx.Send(garbage);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // The newest object list holds the car exactly at one of its recent CAM positions (x = -40 + k
  // metres, y = 1.75: the 0.1 micro-degree wire resolution is ~1 cm), whichever CAM the 10 Hz
  // list last saw (timing-independent: a loaded machine delays the list, not the position).
  const auto v = seen();
  ASSERT_TRUE(v.has_value());
  const double car_x = (*v)["position_m"][0].get<double>();
  EXPECT_NEAR(car_x, std::round(car_x), 0.05) << v->dump();
  EXPECT_GE(car_x, last_sent.x - 6.0) << v->dump();
  EXPECT_LE(car_x, last_sent.x + 0.05) << v->dump();
  EXPECT_NEAR((*v)["position_m"][1].get<double>(), last_sent.y, 0.05) << v->dump();
  EXPECT_EQ(serve.Signal(SIGTERM), 0);
  std::ifstream out(serve.out_path);
  const json summary = json::parse(out);
  const json& x = summary["v2x"];
  EXPECT_EQ(x["cam_rejected"], 1) << x.dump();
  EXPECT_GE(x["cam_accepted"].get<int>(), 6) << x.dump();
  EXPECT_EQ(x["cam_received"].get<int>(), x["cam_accepted"].get<int>() + 1) << x.dump();
  // Accepted CAMs go to the vehicle-report validator; it may refuse one of a burst the CAM
  // thread read late on a starved machine (its rate limit), never more than a few.
  EXPECT_LE(x["cam_reports_accepted"].get<int>(), x["cam_accepted"].get<int>()) << x.dump();
  EXPECT_GE(x["cam_reports_accepted"].get<int>(), 6) << x.dump();
  EXPECT_EQ(summary["vehicle_reports"]["accepted"], x["cam_reports_accepted"]) << summary.dump();
}

// Signed V2X in the service (v2x.security: {dir}; require_signed defaults to true): CAMs signed
// by an AT of the trusted PKI (the first with the certificate, then digests) become vehicles;
// an unsigned CAM and a signed CAM with one bit changed are refused before the CAM decoder and
// counted by reason; status and summary say "signed".
TEST(Serve, SignedCamsAreVerifiedAndUnsignedOnesRefused) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  const std::string src = P2CWS_SOURCE_DIR;
  const std::string dir = ::testing::TempDir() + "/serve-signed";
  v2x::sec::TestPkiOptions po;
  po.out_dir = dir + "/pki";
  po.valid_days = 2;
  v2x::sec::CreateTestPki(po);
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/serve-sig/#", "rec-sig");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  const int cam_port = FreeUdpPort();
  const std::string cfg = dir + "/serve-sig.yaml";
  std::ofstream(cfg) << "rsu_id: serve-sig\n"
                     << "source: {uri: demo, loop: true, realtime: true}\n"
                     << "site: " << src << "/sites/vtest.yaml\n"
                     << "pipeline: {enabled: false}\nhttp: {enabled: false}\n"
                     << "status_period_s: 0.5\n"
                     << "mqtt: {host: 127.0.0.1, port: " << broker.port() << "}\n"
                     << "v2x: {pcap: " << dir << "/serve-sig.pcap, clock: synchronised, "
                     << "cam_listen_port: " << cam_port << ", security: {dir: " << dir
                     << "/pki}}\n";
  ServeProcess serve;
  serve.Start(cfg);
  const site::Site site = site::LoadSite(src + "/sites/vtest.yaml");
  const core::LocalTangentPlane plane(*site.reference);
  auto cred = std::make_shared<const v2x::sec::Credentials>(v2x::sec::Credentials::Load(
      v2x::sec::SecurityFilesInDir(dir + "/pki"), p2cws::testing::NowUnixMs() * 1000));
  v2x::sec::Its1609Signer signer(cred, {});
  v2x::UdpSender tx("127.0.0.1", static_cast<uint16_t>(cam_port));
  auto cam_at = [&](int k, int64_t now_us) {
    const core::GeoPosition g = plane.ToGeo({-40.0 + 1.0 * k, 1.75});
    const v2x::Cam cam = v2x::testing::PassengerCarCam(
        1002, now_us, static_cast<int32_t>(std::lround(g.lat_deg * 1e7)),
        static_cast<int32_t>(std::lround(g.lon_deg * 1e7)), 1000, 900);
    return v2x::testing::CamDatagram(cam, now_us);
  };
  auto send_signed = [&](int k, bool with_certificate) {
    const int64_t now_us = p2cws::testing::NowUnixMs() * 1000;
    if (with_certificate) signer.RequestCertificate();
    tx.Send(signer.Secure(v2x::PacketSigner::Message::kCam, now_us, cam_at(k, now_us)));
  };
  auto seen = [&] {
    for (const auto& o : OnTopic(sub, "p2cws/serve-sig/objects"))
      for (const auto& v : o["vehicles"])
        if (v["id"] == "obu-its-1002") return true;
    return false;
  };
  int k = 0;
  // Until the service listens, every CAM carries the certificate (one that missed the first
  // would wait a second for the next); then digests, the certificate once per second.
  while (!seen() && k < 100) {
    send_signed(k++, true);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(seen()) << "no signed CAM vehicle on the object list after " << k << " CAMs";
  for (int i = 0; i < 12; ++i, ++k) {  // 1.2 s: digest-signed ones and one certificate
    send_signed(k, false);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const int64_t now_us = p2cws::testing::NowUnixMs() * 1000;
  tx.Send(cam_at(k, now_us));  // unsigned
  std::vector<uint8_t> flipped =
      signer.Secure(v2x::PacketSigner::Message::kCam, now_us, cam_at(k + 1, now_us));
  // The SHB latitude's last octet inside the signed unsecuredData: basic header 4, 03 81 00,
  // 40, 03 80 <1-octet length>, common header 8, GN address 8, timestamp 4, latitude 4.
  flipped[4 + 3 + 1 + 3 + 8 + 8 + 4 + 3] ^= 0x01;
  tx.Send(flipped);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(serve.Signal(SIGTERM), 0);
  std::ifstream out(serve.out_path);
  const json summary = json::parse(out);
  const json& x = summary["v2x"];
  EXPECT_EQ(x["cam_security_rejected"], 2) << x.dump();
  EXPECT_GE(x["cam_signature_verified"].get<int>(), 12) << x.dump();
  EXPECT_EQ(x["cam_received"], x["cam_signature_verified"]) << x.dump();
  EXPECT_EQ(x["cam_certificates_learnt"], 1) << x.dump();  // the same AT every time
  EXPECT_EQ(x["security"].get<std::string>().rfind("signed (AT ", 0), 0u) << x.dump();
  bool status_signed = false;
  for (const auto& st : OnTopic(sub, "p2cws/serve-sig/status"))
    if (st.value("v2x_security", "") == "signed") status_signed = true;
  EXPECT_TRUE(status_signed);
}

// MAPEM and SPATEM on one UDP port (the BTP port tells them apart): the service decodes both,
// counts a garbage datagram and a SPATEM sent to the MAPEM's BTP port as rejected, and reports
// the counts and the signal groups it holds in the summary.
TEST(Serve, MapemAndSpatemOverOneUdpPortAreDecodedAndBadOnesCounted) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  const std::string src = P2CWS_SOURCE_DIR;
  const int port = FreeUdpPort();
  const std::string dir = ::testing::TempDir();
  const std::string cfg = dir + "/serve-spat.yaml";
  std::ofstream(cfg) << "rsu_id: serve-spat\n"
                     << "source: {uri: demo, loop: true, realtime: true}\n"
                     << "site: " << src << "/sites/vtest.yaml\n"
                     << "pipeline: {enabled: false}\nhttp: {enabled: false}\n"
                     << "v2x: {pcap: " << dir << "/serve-spat.pcap, mapem_listen_port: " << port
                     << ", spatem_listen_port: " << port << "}\n";
  ServeProcess serve;
  serve.Start(cfg);
  v2x::UdpSender tx("127.0.0.1", static_cast<uint16_t>(port));
  auto framed = [](uint16_t btp, const std::vector<uint8_t>& pdu) {
    return v2x::BuildShbBtpB(v2x::GnConfig{}, {}, 1, btp, pdu, v2x::kTrafficClassMapSpat, 1000);
  };
  v2x::Spatem spat = v2x::testing::SampleSpatem();
  spat.spat.intersections[0].moy.reset();  // no TLC clock: no freshness check against ours
  // Start-up takes a moment: send the MAPEM / SPATEM pair every 200 ms for 4 s, then the bad ones.
  for (int i = 0; i < 20; ++i) {
    tx.Send(framed(v2x::kBtpPortMapem, v2x::EncodeMapem(v2x::testing::SampleIntersectionMapem())));
    tx.Send(framed(v2x::kBtpPortSpatem, v2x::EncodeSpatem(spat)));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  tx.Send(std::vector<uint8_t>(40, 0xAB));
  tx.Send(framed(v2x::kBtpPortMapem, v2x::EncodeSpatem(spat)));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(serve.Signal(SIGTERM), 0);
  std::ifstream out(serve.out_path);
  const json summary = json::parse(out);
  const json& m = summary["mapem_spatem"];
  EXPECT_EQ(m["rejected"], 2) << m.dump();
  EXPECT_GE(m["mapem_accepted"].get<int>(), 1) << m.dump();
  EXPECT_GE(m["spatem_accepted"].get<int>(), 1) << m.dump();
  EXPECT_EQ(m["received"].get<int>(),
            m["mapem_accepted"].get<int>() + m["spatem_accepted"].get<int>() + 2)
      << m.dump();
  EXPECT_EQ(m["signal_groups"], 4) << m.dump();
}

}  // namespace
}  // namespace p2cws::service
