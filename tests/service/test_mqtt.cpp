// MqttLink against a real mosquitto broker on loopback: payloads, retained status and will,
// vehicle reports in, object-list rate, and the broker killed and restarted mid-run (reconnect,
// unexpired warnings arrive, expired ones never, no conflict announced twice).
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "common/mqtt_test_util.h"
#include "core/error.h"
#include "io/vehicle_report.h"
#include "service/mqtt.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::MosquittoBroker;
using p2cws::testing::RecordingSubscriber;
using p2cws::testing::WaitFor;

MqttConfig LinkConfig(int port) {
  MqttConfig c;
  c.port = port;
  c.rsu_id = "rsu-test";
  c.reconnect_min_s = 0.1;
  c.reconnect_max_s = 0.4;
  c.keepalive_s = 5;
  return c;
}

WarningMessage Warn(const std::string& id, WarningKind kind,
                    WarningLevel level = WarningLevel::kWarning) {
  WarningMessage w;
  w.conflict_id = id;
  w.kind = kind;
  w.level = level;
  w.crosswalk_id = "cw1";
  w.pedestrian_id = 12;
  w.pedestrian_m = {1.5, -2.0};
  w.vehicle_id = "obu-7";
  w.vehicle_m = {-20, 1.75};
  w.conflict_in_s = 2.5;
  w.conflict_point_m = {1.5, 1.75};
  w.time_to_conflict_s = 2.4;
  w.p_crossing = 0.83;
  w.maneuver = "left";
  w.observation_t_us = 123456;
  return w;
}

std::vector<json> Payloads(RecordingSubscriber& sub, const std::string& topic) {
  std::vector<json> out;
  for (const auto& m : sub.Messages()) {
    if (m.topic == topic) out.push_back(json::parse(m.payload));
  }
  return out;
}

TEST(MqttLink, WarningLifecyclePayloadsAndRetainedStatus) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start()) << "mosquitto did not start (installed by scripts/setup.sh)";
  RecordingSubscriber sub(broker.port(), "p2cws/rsu-test/#");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));

  auto link = MqttLink::Start(LinkConfig(broker.port()));
  ASSERT_TRUE(WaitFor([&] { return link->State() == BrokerState::kConnected; }, 5));
  link->SetStatus({{"camera", "ok"}});
  // One at a time (messages of one conflict queued together are coalesced to the newest).
  int64_t acked = 0;
  for (const auto& w :
       {Warn("c1", WarningKind::kNew), Warn("c1", WarningKind::kUpdate, WarningLevel::kImminent),
        Warn("c1", WarningKind::kCancel),
        // An update for a conflict nobody announced goes out as its `new`.
        Warn("c2", WarningKind::kUpdate)}) {
    link->PublishWarning(w);
    ASSERT_TRUE(WaitFor([&] { return link->Stats().warnings_acked == acked + 1; }, 5));
    ++acked;
  }
  ASSERT_TRUE(WaitFor([&] { return Payloads(sub, "p2cws/rsu-test/warnings").size() == 4; }, 5));

  const auto w = Payloads(sub, "p2cws/rsu-test/warnings");
  EXPECT_EQ(w[0]["conflict_id"], "c1");
  EXPECT_EQ(w[0]["kind"], "new");
  EXPECT_EQ(w[0]["seq"], 0);
  EXPECT_EQ(w[1]["kind"], "update");
  EXPECT_EQ(w[1]["level"], "imminent");
  EXPECT_EQ(w[1]["seq"], 1);
  EXPECT_EQ(w[2]["kind"], "cancel");
  EXPECT_EQ(w[3]["conflict_id"], "c2");
  EXPECT_EQ(w[3]["kind"], "new");
  EXPECT_EQ(w[0]["crosswalk_id"], "cw1");
  EXPECT_EQ(w[0]["pedestrian"]["id"], 12);
  EXPECT_EQ(w[0]["pedestrian"]["position_m"], json::array({1.5, -2.0}));
  EXPECT_EQ(w[0]["vehicle"]["id"], "obu-7");
  EXPECT_EQ(w[0]["conflict"]["point_m"], json::array({1.5, 1.75}));
  EXPECT_DOUBLE_EQ(w[0]["time_to_conflict_s"].get<double>(), 2.4);
  EXPECT_DOUBLE_EQ(w[0]["p_crossing"].get<double>(), 0.83);
  EXPECT_EQ(w[0]["maneuver"], "left");
  EXPECT_EQ(w[0]["red_light_runner"], false);
  EXPECT_EQ(w[0]["observation_t_us"], 123456);
  // Validity 2.5 s from the glass time: expires_unix_ms - issued = 2500 ms (within clock steps).
  const int64_t validity =
      w[0]["expires_unix_ms"].get<int64_t>() - w[0]["issued_unix_ms"].get<int64_t>();
  EXPECT_NEAR(static_cast<double>(validity), 2500, 20);
  for (const auto& m : sub.Messages()) {
    if (m.topic != "p2cws/rsu-test/warnings") continue;
    EXPECT_EQ(m.qos, 1);
    // The broker forwards the remaining expiry: 2 s (2.5 rounded down), or 1 after a second.
    EXPECT_GE(m.expiry_s, 1);
    EXPECT_LE(m.expiry_s, 2);
  }

  // Retained status: a subscriber that comes later gets it at once.
  ASSERT_TRUE(WaitFor([&] { return link->Stats().status_sent >= 1; }, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  RecordingSubscriber late(broker.port(), "p2cws/rsu-test/status", "late");
  ASSERT_TRUE(WaitFor([&] { return !late.Messages().empty(); }, 5));
  const auto st = json::parse(late.Messages().back().payload);
  EXPECT_TRUE(late.Messages().back().retained);
  EXPECT_EQ(st["state"], "online");
  EXPECT_EQ(st["camera"], "ok");
  EXPECT_EQ(st["rsu_id"], "rsu-test");

  // Clean stop: active conflicts are cancelled and the retained status says offline/shutdown.
  link->PublishWarning(Warn("c3", WarningKind::kNew));
  ASSERT_TRUE(WaitFor([&] { return link->Stats().warnings_acked == 5; }, 5));
  link->Stop(2.0);
  // c2 and c3 were active: both get their cancel.
  ASSERT_TRUE(WaitFor([&] { return Payloads(sub, "p2cws/rsu-test/warnings").size() == 7; }, 5));
  const auto all = Payloads(sub, "p2cws/rsu-test/warnings");
  std::set<std::string> cancelled;
  for (size_t i = 5; i < 7; ++i) {
    EXPECT_EQ(all[i]["kind"], "cancel");
    cancelled.insert(all[i]["conflict_id"].get<std::string>());
  }
  EXPECT_EQ(cancelled, (std::set<std::string>{"c2", "c3"}));
  RecordingSubscriber after(broker.port(), "p2cws/rsu-test/status", "after");
  ASSERT_TRUE(WaitFor([&] { return !after.Messages().empty(); }, 5));
  const auto off = json::parse(after.Messages().back().payload);
  EXPECT_EQ(off["state"], "offline");
  EXPECT_EQ(off["reason"], "shutdown");
}

TEST(MqttLink, VehicleReportsAreValidatedAndCounted) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  io::VehicleReportValidator validator({});
  std::atomic<double> now{100.0};
  auto link = MqttLink::Start(LinkConfig(broker.port()), &validator, [&] { return now.load(); });
  ASSERT_TRUE(WaitFor([&] { return link->State() == BrokerState::kConnected; }, 5));
  RecordingSubscriber obu(broker.port(), "unused/topic", "obu");
  ASSERT_TRUE(WaitFor([&] { return obu.Subscribed() > 0; }, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // link's SUBSCRIBE is through
  const std::string topic = "p2cws/rsu-test/vehicle_reports";
  obu.Publish(topic,
              R"({"id":"obu-7","t_s":100,"x_m":-20,"y_m":1.75,"speed_mps":12,"heading_deg":90})");
  obu.Publish(topic, "garbage");
  obu.Publish(topic,
              R"({"id":"obu-8","t_s":100,"x_m":0,"y_m":0,"speed_mps":500,"heading_deg":90})");
  ASSERT_TRUE(WaitFor([&] { return link->Stats().reports_received == 3; }, 5));
  const auto s = validator.Stats();
  EXPECT_EQ(s.accepted, 1);
  EXPECT_EQ(s.rejected[static_cast<int>(io::ReportReject::kNotJson)], 1);
  EXPECT_EQ(s.rejected[static_cast<int>(io::ReportReject::kSpeedImplausible)], 1);
  const auto veh = validator.Vehicles(100);
  ASSERT_EQ(veh.size(), 1u);
  EXPECT_EQ(veh[0].id, "obu-7");
  EXPECT_NEAR(veh[0].velocity_mps.x, 12, 1e-9);
}

TEST(MqttLink, ObjectListsAreRateLimitedQos0) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/rsu-test/objects");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  MqttConfig c = LinkConfig(broker.port());
  c.objects_rate_hz = 5;
  auto link = MqttLink::Start(c);
  ASSERT_TRUE(WaitFor([&] { return link->State() == BrokerState::kConnected; }, 5));
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 100; ++i) {  // 100 frames at ~100 fps
    ObjectList o;
    o.frame_index = i;
    o.pedestrians.push_back({});
    o.pedestrians.back().id = 3;
    o.pedestrians.back().p_crossing = 0.25;
    o.vehicles.push_back({"cam-4", "camera", core::ObjectClass::kCar, {1, 2}, 3, 90});
    link->PublishObjects(o);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto got = Payloads(sub, "p2cws/rsu-test/objects");
  // At most one per 1/5 s window (plus the first), and the newest frames, not the first ones.
  EXPECT_LE(got.size(), static_cast<size_t>(elapsed * 5) + 2);
  ASSERT_GE(got.size(), 2u);
  EXPECT_GT(got.back()["frame_index"].get<int>(), 80);
  EXPECT_EQ(got[0]["pedestrians"][0]["id"], 3);
  EXPECT_DOUBLE_EQ(got[0]["pedestrians"][0]["p_crossing"].get<double>(), 0.25);
  EXPECT_TRUE(got[0]["pedestrians"][0]["position_m"].is_null());
  EXPECT_EQ(got[0]["vehicles"][0]["class"], "car");
  for (const auto& m : sub.Messages()) EXPECT_EQ(m.qos, 0);
  EXPECT_GT(link->Stats().objects_skipped, 50);
}

// The acceptance scenario: conflicts re-issued at 10 Hz while the broker is SIGKILLed for 3 s
// (longer than the 2.5 s validity) and restarted on the same port.
//   A: active all along                -> announced once, updates resume after the restart
//   B: starts and ends while down      -> never on the wire
//   C: starts while down, goes silent 2.7 s before the restart -> expired, never delivered
//   D: starts while down, still active -> arrives after the restart, as `new`
TEST(MqttLink, BrokerKilledAndRestartedMidRun) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/rsu-test/warnings");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(1300));  // session autosaved (1 s)
  auto link = MqttLink::Start(LinkConfig(broker.port()));
  ASSERT_TRUE(WaitFor([&] { return link->State() == BrokerState::kConnected; }, 5));

  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::atomic<bool> done{false};
  std::thread engine([&] {  // the warning engine: every conflict re-issued at 10 Hz
    std::set<std::string> started;
    auto issue = [&](const std::string& id, bool active) {
      if (active) {
        link->PublishWarning(
            Warn(id, started.count(id) ? WarningKind::kUpdate : WarningKind::kNew));
        started.insert(id);
      } else if (started.count(id)) {
        link->PublishWarning(Warn(id, WarningKind::kCancel));
        started.erase(id);
      }
    };
    while (!done) {
      const double t = since();
      issue("A", t < 7.5);
      issue("B", t > 2.0 && t < 2.6);
      issue("C", t > 1.6 && t < 2.0);
      issue("D", t > 3.5 && t < 7.5);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  broker.Kill();  // t = 1.5 s
  EXPECT_TRUE(WaitFor([&] { return link->State() != BrokerState::kConnected; }, 2));
  while (since() < 4.7) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double down_s = since();
  ASSERT_TRUE(broker.Start());  // t = 4.7 s: C's last message (t < 2.0) expired at < 4.5 s
  EXPECT_TRUE(WaitFor([&] { return link->State() == BrokerState::kConnected; }, 2))
      << "not reconnected within 2 s (backoff capped at 0.4 s)";
  while (since() < 8.5) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  done = true;
  engine.join();
  ASSERT_TRUE(WaitFor([&] { return link->PendingWarnings() == 0; }, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  std::map<std::string, std::set<int64_t>> new_seqs, seqs;
  std::map<std::string, int> first_kind_new;
  for (const auto& m : sub.Messages()) {
    const json w = json::parse(m.payload);
    const std::string id = w["conflict_id"];
    // Never delivered late: received before its expiry (same host clock).
    EXPECT_LE(m.unix_ms, w["expires_unix_ms"].get<int64_t>()) << m.payload;
    if (seqs[id].empty()) first_kind_new[id] = w["kind"] == "new";
    seqs[id].insert(w["seq"].get<int64_t>());
    if (w["kind"] == "new") new_seqs[id].insert(w["seq"].get<int64_t>());
  }
  EXPECT_EQ(seqs.count("B"), 0u) << "B lived and died while the broker was down";
  EXPECT_EQ(seqs.count("C"), 0u) << "C's warnings expired before the broker came back";
  ASSERT_EQ(seqs.count("A"), 1u);
  ASSERT_EQ(seqs.count("D"), 1u);
  for (const auto& [id, s] : new_seqs) EXPECT_EQ(s.size(), 1u) << id << " announced twice";
  EXPECT_TRUE(first_kind_new["A"]);
  EXPECT_TRUE(first_kind_new["D"]);
  EXPECT_EQ(new_seqs["A"], (std::set<int64_t>{0}));
  // A resumed after the restart: seq numbers past what was issued before the kill (15 at 10 Hz).
  EXPECT_GT(*seqs["A"].rbegin(), 60);
  const auto st = link->Stats();
  EXPECT_GE(st.connects, 2);
  EXPECT_GE(st.disconnects, 1);
  EXPECT_GT(st.warnings_expired + st.warnings_coalesced, 0);
  (void)down_s;
}

// TLS with a CA made here (openssl) and username/password (mosquitto_passwd): the link
// connects and delivers; a wrong password is refused by the broker and the link keeps retrying.
TEST(MqttLink, TlsAndPassword) {
  const std::string dir = ::testing::TempDir() + "/mqtt-tls-" + std::to_string(getpid());
  const std::string cmd =
      "set -e; mkdir -p " + dir + "; cd " + dir +
      "; openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem -days 2 "
      "-subj /CN=p2cws-test-ca 2>/dev/null"
      "; openssl req -newkey rsa:2048 -nodes -keyout server.key -out server.csr "
      "-subj /CN=127.0.0.1 2>/dev/null"
      "; printf 'subjectAltName=IP:127.0.0.1' > san.ext"
      "; openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial "
      "-out server.pem -days 2 -extfile san.ext 2>/dev/null"
      "; mosquitto_passwd -b -c passwd rsu secret-pw";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "openssl / mosquitto_passwd failed";
  MosquittoBroker broker("cafile " + dir + "/ca.pem\ncertfile " + dir + "/server.pem\nkeyfile " +
                         dir + "/server.key\nallow_anonymous false\npassword_file " + dir +
                         "/passwd\n");
  ASSERT_TRUE(broker.Start());
  MqttConfig c = LinkConfig(broker.port());
  c.tls.enabled = true;
  c.tls.ca_file = dir + "/ca.pem";
  c.username = "rsu";
  c.password = "wrong";
  auto bad = MqttLink::Start(c);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_NE(bad->State(), BrokerState::kConnected);
  EXPECT_GE(bad->Stats().connect_failures, 1);
  bad->Stop(0);
  c.password = "secret-pw";
  auto link = MqttLink::Start(c);
  ASSERT_TRUE(WaitFor([&] { return link->State() == BrokerState::kConnected; }, 5));
  link->PublishWarning(Warn("tls-1", WarningKind::kNew));
  EXPECT_TRUE(WaitFor([&] { return link->Stats().warnings_acked == 1; }, 5));
}

TEST(MqttLink, BadConfigNamesTheKey) {
  MqttConfig c;
  c.port = 70000;
  try {
    MqttLink::Start(c);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'port'"), std::string::npos) << e.what();
  }
  c = MqttConfig{};
  c.tls.enabled = true;
  c.tls.ca_file = "/nonexistent/ca.pem";
  try {
    MqttLink::Start(c);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("tls.ca_file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace p2cws::service
