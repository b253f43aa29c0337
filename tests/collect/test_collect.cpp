// `p2cws collect` end to end against real servers: a PostgreSQL cluster made here, an "RSU"
// mosquitto that bridges p2cws/<rsu>/conflicts to a "city" mosquitto as
// city/rsu/<rsu>/conflicts (deploy/mosquitto-bridge.conf, local and without TLS), and the
// records of two RSUs' conflict databases (SQLite, the schema of docs/ANALYTICS.md), made by
// hand or by two `p2cws serve` runs of the demo.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "collect/collector.h"
#include "common/mqtt_test_util.h"
#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"
#include "pg_test_cluster.h"
#include "report/load.h"
#include "report/report.h"
#include "report/report_test_db.h"

namespace p2cws::testing {
namespace {

using nlohmann::json;

constexpr int kPerRsu = 60;

// The record an RSU publishes for a row (docs/schemas/conflict.schema.json): every column.
json RecordJson(const report::ConflictRow& r) {
  auto opt = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  return {{"conflict_id", r.conflict_id},
          {"rsu_id", r.rsu_id},
          {"camera", r.camera},
          {"crosswalk_id", opt(r.crosswalk_id)},
          {"lane_id", opt(r.lane_id)},
          {"maneuver", r.maneuver},
          {"pedestrian_id", r.pedestrian_id},
          {"vehicle_id", r.vehicle_id},
          {"vehicle_source", r.vehicle_source},
          {"vehicle_class", r.vehicle_class},
          {"start_unix_ms", r.start_unix_ms},
          {"end_unix_ms", r.end_unix_ms},
          {"max_level", r.max_level},
          {"min_ttc_s", opt(r.min_ttc_s)},
          {"pet_s", opt(r.pet_s)},
          {"min_distance_m", opt(r.min_distance_m)},
          {"vehicle_speed_mps", opt(r.vehicle_speed_mps)},
          {"pedestrian_speed_mps", opt(r.pedestrian_speed_mps)},
          {"p_cross_max", opt(r.p_cross_max)},
          {"point_x_m", opt(r.point_x_m)},
          {"point_y_m", opt(r.point_y_m)},
          {"clip", opt(r.clip)}};
}

// Every column but `source`.
void ExpectSameRows(const report::ConflictData& a, const report::ConflictData& b) {
  ASSERT_EQ(a.conflicts.size(), b.conflicts.size());
  for (size_t i = 0; i < a.conflicts.size(); ++i) {
    EXPECT_EQ(RecordJson(a.conflicts[i]), RecordJson(b.conflicts[i])) << "row " << i;
  }
  ASSERT_EQ(a.counts.size(), b.counts.size());
  for (size_t i = 0; i < a.counts.size(); ++i) {
    const auto &x = a.counts[i], &y = b.counts[i];
    EXPECT_EQ(std::tie(x.rsu_id, x.camera, x.bucket_unix_ms, x.crosswalk_id, x.pedestrians,
                       x.vehicles, x.crossings),
              std::tie(y.rsu_id, y.camera, y.bucket_unix_ms, y.crosswalk_id, y.pedestrians,
                       y.vehicles, y.crossings));
  }
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const auto &x = a.cameras[i], &y = b.cameras[i];
    EXPECT_EQ(std::tie(x.rsu_id, x.camera, x.updated_unix_ms, x.width_px, x.height_px, x.image_jpeg,
                       x.px_to_m, x.site_json),
              std::tie(y.rsu_id, y.camera, y.updated_unix_ms, y.width_px, y.height_px, y.image_jpeg,
                       y.px_to_m, y.site_json));
  }
}

// Varied rows: every level, NULLs, crosswalk-less points, clips, awkward doubles.
void FillRsu(TestDb& db, const std::string& rsu, int seed) {
  for (int i = 0; i < kPerRsu; ++i) {
    TestConflict c;
    c.rsu_id = rsu;
    c.conflict_id = i + 1;
    c.start_unix_ms = kJan1Ms + (i % 24) * kHourMs + i * 61000 + seed;
    c.max_level = i % 3 == 0 ? "imminent" : (i % 3 == 1 ? "warning" : "advisory");
    c.maneuver = i % 4 == 0 ? "left" : (i % 4 == 1 ? "right" : "straight");
    if (i % 5 == 0) c.crosswalk_id.reset();
    if (i % 7 == 0) c.pet_s.reset();
    c.pet_s = c.pet_s ? std::optional<double>(0.1 * i + seed * 0.01) : std::nullopt;
    c.min_ttc_s = i % 11 == 0 ? std::nullopt : std::optional<double>(0.3 + 0.1 * (i % 50));
    c.point_x_m = 2.0 + (i % 6) + 1.0 / 3.0;
    c.point_y_m = 3.0 + (i % 3);
    if (i % 9 == 0) c.clip = "clips/" + rsu + "-" + std::to_string(i) + ".mp4";
    db.AddConflict(c);
  }
  db.AddCount(rsu, kJan1Ms, "", 10 + seed, 20);
  db.AddCount(rsu, kJan1Ms + 900000, "cw1", 3, 4 + seed);
  db.AddCamera(rsu, "main", 640, 480, {0xff, 0xd8, 0x00, 0x5c, 0x78, 0xff, 0xd9},
               std::string(kAffinePxToM), kSiteJson);
}

// The counts and cameras rows copied into PostgreSQL (the collector stores conflicts only).
void CopyCountsAndCameras(PgCluster& pg, const report::ConflictData& d) {
  for (const auto& c : d.counts) {
    pg.Query(
        "INSERT INTO counts_15min VALUES ($1, $2, $3, $4, $5, $6, $7)",
        {c.rsu_id, c.camera, std::to_string(c.bucket_unix_ms), c.crosswalk_id,
         std::to_string(c.pedestrians), std::to_string(c.vehicles), std::to_string(c.crossings)});
  }
  for (const auto& c : d.cameras) {
    std::string hex = "\\x";
    for (unsigned char b : c.image_jpeg) {
      const char* digits = "0123456789abcdef";
      hex += digits[b >> 4];
      hex += digits[b & 15];
    }
    pg.Query("INSERT INTO cameras VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
             {c.rsu_id, c.camera, std::to_string(c.updated_unix_ms), std::to_string(c.width_px),
              std::to_string(c.height_px), hex, *c.px_to_m, c.site_json});
  }
}

// The collector on a thread of this process.
class InProcessCollector {
 public:
  explicit InProcessCollector(collect::CollectOptions o) : o_(std::move(o)) {
    thread_ = std::thread([this] {
      try {
        summary_ = collect::RunCollector(o_, &stop_);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    });
  }
  ~InProcessCollector() { Stop(); }
  const collect::CollectSummary& Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    EXPECT_EQ(error_, "");
    return summary_;
  }

 private:
  collect::CollectOptions o_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  collect::CollectSummary summary_;
  std::string error_;
};

class CollectCity : public ::testing::Test {
 protected:
  void SetUp() override {
    P2CWS_REQUIRE_POSTGRES_SERVER();
    P2CWS_REQUIRE_MOSQUITTO();
    pg_ = std::make_unique<PgCluster>();
    ASSERT_TRUE(pg_->initialised()) << "initdb failed, see " << pg_->dir() << "/initdb.log";
    ASSERT_TRUE(pg_->Start()) << "pg_ctl start failed, see " << pg_->dir() << "/server.log";
    // Deep queues: the defaults (1000 messages per session) would drop during the outages.
    city_ = std::make_unique<MosquittoBroker>("max_queued_messages 100000\n");
    ASSERT_TRUE(city_->Start());
    const std::string bridge =
        "max_queued_messages 100000\n"
        "connection rsu-to-city\n"
        "address 127.0.0.1:" +
        std::to_string(city_->port()) +
        "\n"
        "bridge_protocol_version mqttv50\n"
        "remote_clientid rsu-bridge-" +
        std::to_string(getpid()) +
        "\n"
        "cleansession false\n"
        "keepalive_interval 5\n"
        "restart_timeout 1 1\n"
        "try_private true\n"
        "topic conflicts out 1 p2cws/rsu-a/ city/rsu/rsu-a/\n"
        "topic conflicts out 1 p2cws/rsu-b/ city/rsu/rsu-b/\n";
    rsu_ = std::make_unique<MosquittoBroker>(bridge);
    ASSERT_TRUE(rsu_->Start());
    dir_ = TestDir("collect_" +
                   std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  }

  collect::CollectOptions Options() const {
    collect::CollectOptions o;
    o.mqtt_port = city_->port();
    o.postgres_uri = pg_->uri();
    o.client_id = "p2cws-collect-test-" + std::to_string(getpid());
    o.retry_min_s = 0.2;
    o.retry_max_s = 1;
    return o;
  }

  // Waits for the collector's schema and subscription; `settle_s` > 2 autosave intervals
  // (1 s, whole seconds) puts the session into the city broker's persisted state as well.
  void WaitSubscribed(double settle_s = 1.0) {
    ASSERT_TRUE(WaitFor([&] { return pg_->Count() >= 0; }, 10)) << "no schema";
    std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
  }

  std::unique_ptr<PgCluster> pg_;
  std::unique_ptr<MosquittoBroker> city_, rsu_;
  std::string dir_;
};

TEST_F(CollectCity, EveryConflictOnceAcrossACityBrokerRestartAndTheReportAgrees) {
  TestDb a(dir_ + "/a.sqlite"), b(dir_ + "/b.sqlite");
  FillRsu(a, "rsu-a", 0);
  FillRsu(b, "rsu-b", 7);
  report::ConflictData want;
  report::Merge(want, report::LoadSqlite(a.path(), {}));
  report::Merge(want, report::LoadSqlite(b.path(), {}));
  ASSERT_EQ(want.conflicts.size(), 2u * kPerRsu);

  InProcessCollector collector(Options());
  WaitSubscribed(3.5);
  RecordingSubscriber rsu_side(rsu_->port(), "nothing/here", "rsu-publisher");
  ASSERT_TRUE(WaitFor([&] { return rsu_side.Connects() > 0; }, 10));
  auto publish = [&](size_t from, size_t to) {
    for (size_t i = from; i < to; ++i) {
      const auto& r = want.conflicts[i];
      rsu_side.Publish("p2cws/" + r.rsu_id + "/conflicts", RecordJson(r).dump());
    }
  };
  const size_t half = want.conflicts.size() / 2;
  publish(0, half);
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == static_cast<int64_t>(half); }, 20))
      << pg_->Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // the city broker saves state

  // The city broker dies; the RSU side goes on publishing (the bridge queues), and a record
  // is sent twice (a QoS 1 re-delivery).
  city_->Kill();
  publish(half, want.conflicts.size());
  publish(0, 5);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_TRUE(city_->Start());
  ASSERT_TRUE(
      WaitFor([&] { return pg_->Count() == static_cast<int64_t>(want.conflicts.size()); }, 30))
      << pg_->Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // any late duplicate lands
  const collect::CollectSummary s = collector.Stop();
  EXPECT_EQ(s.stored, static_cast<int64_t>(want.conflicts.size()));
  EXPECT_GE(s.duplicates, 5);
  EXPECT_EQ(s.received, s.stored + s.duplicates);
  EXPECT_TRUE(s.rejected.empty());
  EXPECT_GE(s.mqtt_connects, 2);
  EXPECT_EQ(s.unstored_at_exit, 0);
  EXPECT_EQ(pg_->Count(), static_cast<int64_t>(want.conflicts.size()));

  // The same rows, column for column, through the report's PostgreSQL loader.
  CopyCountsAndCameras(*pg_, want);
  const report::ConflictData got = report::LoadPostgres(pg_->uri(), {});
  ExpectSameRows(got, want);

  // The report from PostgreSQL gives the numbers and figures of the report from the files.
  report::ReportOptions from_files, from_pg;
  from_files.sqlite_paths = {a.path(), b.path()};
  from_files.out_dir = dir_ + "/report_sqlite";
  from_pg.postgres_uri = pg_->uri();
  from_pg.out_dir = dir_ + "/report_pg";
  const report::ReportSummary rf = report::WriteReport(from_files);
  const report::ReportSummary rp = report::WriteReport(from_pg);
  EXPECT_EQ(rp.conflicts, 2 * kPerRsu);
  EXPECT_EQ(rp.conflicts, rf.conflicts);
  EXPECT_EQ(rp.by_level, rf.by_level);
  EXPECT_EQ(rp.count_rows, rf.count_rows);
  EXPECT_EQ(rp.cameras, rf.cameras);
  EXPECT_EQ(rp.figure_files, rf.figure_files);
  for (const auto& f : rf.figure_files) {
    std::ifstream x(from_files.out_dir + "/" + f, std::ios::binary),
        y(from_pg.out_dir + "/" + f, std::ios::binary);
    std::stringstream xs, ys;
    xs << x.rdbuf();
    ys << y.rdbuf();
    EXPECT_TRUE(xs.str() == ys.str()) << f << " differs";
  }
}

// Two RSUs as deployed: `p2cws serve` on the demo (offline, its first 170 frames: 3 conflicts
// each), each publishing to the RSU broker, which bridges to the city broker: every conflict of
// both units' stores is in PostgreSQL exactly once, column for column.
TEST_F(CollectCity, TwoRsusDemoRunsEachConflictOnceInPostgres) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  InProcessCollector collector(Options());
  WaitSubscribed(2);
  const std::string src = P2CWS_SOURCE_DIR;
  report::ConflictData want;
  for (const std::string rsu : {"rsu-a", "rsu-b"}) {
    const std::string cfg = dir_ + "/" + rsu + ".yaml";
    std::ofstream(cfg) << "rsu_id: " << rsu << "\n"
                       << "source: {uri: " << core::DemoVideo() << "}\n"
                       << "site: " << src << "/sites/vtest.yaml\n"
                       << "pipeline: {config: " << src << "/sites/vtest.yaml}\n"
                       << "vehicle_reports_file: " << src << "/sites/vtest-obu.jsonl\n"
                       << "http: {enabled: false}\n"
                       << "mqtt: {host: 127.0.0.1, port: " << rsu_->port() << "}\n"
                       << "runtime: {live: false, max_frames: 170}\n"
                       << "state_dir: " << dir_ << "/" << rsu << "-state\n"
                       << "analytics: {db: " << dir_ << "/" << rsu << ".sqlite, clips: false}\n";
    const auto r = RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
    ASSERT_EQ(r.status, 0) << r.out;
    report::Merge(want, report::LoadSqlite(dir_ + "/" + rsu + ".sqlite", {}));
  }
  ASSERT_EQ(want.conflicts.size(), 6u);
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == 6; }, 30)) << pg_->Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // a late duplicate would land
  const collect::CollectSummary s = collector.Stop();
  EXPECT_EQ(s.stored, 6);
  EXPECT_EQ(s.received, s.stored + s.duplicates);
  EXPECT_TRUE(s.rejected.empty());
  const report::ConflictData got = report::LoadPostgres(pg_->uri(), {});
  ASSERT_EQ(got.conflicts.size(), want.conflicts.size());
  for (size_t i = 0; i < got.conflicts.size(); ++i) {
    EXPECT_EQ(RecordJson(got.conflicts[i]), RecordJson(want.conflicts[i])) << "row " << i;
  }
}

TEST_F(CollectCity, APostgresOutageLosesNothing) {
  InProcessCollector collector(Options());
  WaitSubscribed();
  RecordingSubscriber pub(city_->port(), "nothing/here", "city-publisher");
  ASSERT_TRUE(WaitFor([&] { return pub.Connects() > 0; }, 10));
  auto publish = [&](int from, int to) {
    for (int i = from; i < to; ++i) {
      report::ConflictRow r;
      r.rsu_id = "rsu-" + std::to_string(i % 3);
      r.conflict_id = i + 1;
      r.camera = "main";
      r.maneuver = "straight";
      r.vehicle_source = "camera";
      r.vehicle_class = "car";
      r.start_unix_ms = kJan1Ms + i;
      r.end_unix_ms = kJan1Ms + i + 1000;
      r.max_level = "warning";
      r.pet_s = 0.5 + i;
      pub.Publish("city/rsu/" + r.rsu_id + "/conflicts", RecordJson(r).dump());
    }
  };
  publish(0, 20);
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == 20; }, 20)) << pg_->Count();
  ASSERT_TRUE(pg_->Stop());  // -m fast: the collector's connection is closed by the server
  publish(20, 70);           // the first of these meets the outage; the MQTT side pauses
  std::this_thread::sleep_for(std::chrono::seconds(3));
  publish(70, 100);  // queued by the city broker for the paused session
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ASSERT_TRUE(pg_->Start());
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == 100; }, 30)) << pg_->Count();
  const collect::CollectSummary s = collector.Stop();
  EXPECT_EQ(s.stored, 100);
  EXPECT_GE(s.db_failures + s.db_connects, 2);  // the loss was met and the store reconnected
  EXPECT_GE(s.db_connects, 2);
  EXPECT_GE(s.mqtt_pauses, 1);
  EXPECT_GE(s.mqtt_connects, 2);  // resumed after the outage
  EXPECT_EQ(s.unstored_at_exit, 0);
  const auto ids = pg_->Query(
      "SELECT COUNT(DISTINCT (rsu_id, conflict_id)), MIN(conflict_id), "
      "MAX(conflict_id) FROM conflicts");
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_EQ(*ids[0][0], "100");
  EXPECT_EQ(*ids[0][1], "1");
  EXPECT_EQ(*ids[0][2], "100");
}

TEST_F(CollectCity, BadMessagesAreCountedAndHostileIdsStoredVerbatim) {
  InProcessCollector collector(Options());
  WaitSubscribed();
  RecordingSubscriber pub(city_->port(), "nothing/here", "city-publisher");
  ASSERT_TRUE(WaitFor([&] { return pub.Connects() > 0; }, 10));
  report::ConflictRow good;
  good.rsu_id = "rsu-a";
  good.conflict_id = 1;
  good.camera = "main";
  good.maneuver = "left";
  good.vehicle_source = "obu";
  good.vehicle_class = "unknown";
  good.start_unix_ms = kJan1Ms;
  good.end_unix_ms = kJan1Ms + 2000;
  good.max_level = "imminent";
  const std::string topic = "city/rsu/rsu-a/conflicts";
  pub.Publish(topic, "this is not JSON");
  pub.Publish(topic, "[\"an\", \"array\"]");
  json missing = RecordJson(good);
  missing.erase("max_level");
  pub.Publish(topic, missing.dump());
  json bad_enum = RecordJson(good);
  bad_enum["max_level"] = "severe";
  pub.Publish(topic, bad_enum.dump());
  json huge = RecordJson(good);
  huge["clip"] = std::string(1024 * 1024, 'x');
  pub.Publish(topic, huge.dump());
  report::ConflictRow evil = good;
  evil.rsu_id = "x'); DROP TABLE conflicts; --";
  evil.crosswalk_id = "\"; DELETE FROM conflicts WHERE ''='";
  evil.clip = "$1 ?1 \\x00 %s";
  pub.Publish(topic, RecordJson(evil).dump());
  pub.Publish(topic, RecordJson(good).dump());
  pub.Publish(topic, RecordJson(good).dump());  // duplicate
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == 2; }, 20)) << pg_->Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const collect::CollectSummary s = collector.Stop();
  EXPECT_EQ(s.received, 8);
  EXPECT_EQ(s.stored, 2);
  EXPECT_EQ(s.duplicates, 1);
  const std::map<std::string, int64_t> want = {
      {"not_json", 1}, {"not_object", 1}, {"missing_key", 1}, {"bad_value", 1}, {"too_large", 1}};
  EXPECT_EQ(s.rejected, want);
  const auto rows =
      pg_->Query("SELECT rsu_id, crosswalk_id, clip FROM conflicts WHERE rsu_id <> 'rsu-a'");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(*rows[0][0], evil.rsu_id);
  EXPECT_EQ(*rows[0][1], *evil.crosswalk_id);
  EXPECT_EQ(*rows[0][2], *evil.clip);
}

TEST_F(CollectCity, StoresThousandsOfRecordsAndReportsTheRate) {
  InProcessCollector collector(Options());
  WaitSubscribed();
  RecordingSubscriber pub(city_->port(), "nothing/here", "city-publisher");
  ASSERT_TRUE(WaitFor([&] { return pub.Connects() > 0; }, 10));
  constexpr int kRecords = 5000;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kRecords; ++i) {
    report::ConflictRow r;
    r.rsu_id = "rsu-" + std::to_string(i % 10);
    r.conflict_id = i + 1;
    r.camera = "main";
    r.maneuver = "straight";
    r.vehicle_source = "camera";
    r.vehicle_class = "car";
    r.start_unix_ms = kJan1Ms + i * 1000;
    r.end_unix_ms = r.start_unix_ms + 3000;
    r.max_level = "advisory";
    r.min_ttc_s = 1.0 + i % 5;
    pub.Publish("city/rsu/" + r.rsu_id + "/conflicts", RecordJson(r).dump());
  }
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == kRecords; }, 60)) << pg_->Count();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const collect::CollectSummary summary = collector.Stop();
  EXPECT_EQ(summary.stored, kRecords);
  std::printf(
      "[ measured ] %d records published and stored in %.2f s: %.0f records/s "
      "(queue peak %zu)\n",
      kRecords, s, kRecords / s, summary.queue_peak);
  RecordProperty("records_per_s", std::to_string(static_cast<int>(kRecords / s)));
}

// `p2cws collect` as a process: SIGTERM ends it with the JSON summary on stdout, exit 0.
TEST_F(CollectCity, CommandStopsOnSigtermWithTheSummary) {
  P2CWS_REQUIRE_BINARY();
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    const std::string port = std::to_string(city_->port());
    const std::string uri = pg_->uri();
    execl(BinaryPath().c_str(), "p2cws", "collect", "--mqtt-host", "127.0.0.1", "--mqtt-port",
          port.c_str(), "--topic", "city/rsu/+/conflicts", "--postgres", uri.c_str(), "--client-id",
          "collect-cli-test", "--run-for", "120", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  WaitSubscribed();
  RecordingSubscriber pub(city_->port(), "nothing/here", "city-publisher");
  ASSERT_TRUE(WaitFor([&] { return pub.Connects() > 0; }, 10));
  report::ConflictRow r;
  r.rsu_id = "rsu-a";
  r.camera = "main";
  r.maneuver = "unknown";
  r.vehicle_source = "cam";
  r.vehicle_class = "truck";
  r.max_level = "warning";
  for (int i = 1; i <= 3; ++i) {
    r.conflict_id = i;
    pub.Publish("city/rsu/rsu-a/conflicts", RecordJson(r).dump());
  }
  pub.Publish("city/rsu/rsu-a/conflicts", "{");
  ASSERT_TRUE(WaitFor([&] { return pg_->Count() == 3; }, 20)) << pg_->Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(pid, SIGTERM);
  std::string text;
  char buf[4096];
  ssize_t n;
  while ((n = read(out[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<size_t>(n));
  close(out[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << text;
  const json j = json::parse(text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << text;
  EXPECT_EQ(j["stored"], 3);
  EXPECT_EQ(j["duplicates"], 0);
  EXPECT_EQ(j["rejected"]["not_json"], 1);
  EXPECT_EQ(j["rejected_total"], 1);
  EXPECT_EQ(j["stop_reason"], "signal");
  EXPECT_EQ(j["unstored_at_exit"], 0);
}

TEST(CollectCli, AnUnreachableDatabaseIsAConfigurationError) {
  P2CWS_REQUIRE_BINARY();
  const int port = FreeLoopbackPort();
  const CliResult r = RunP2cws(
      "collect --mqtt-port " + std::to_string(FreeLoopbackPort()) +
          " --postgres postgresql://collect:s3cret@127.0.0.1:" + std::to_string(port) + "/p2cws",
      true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("cannot connect"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("collect:***@127.0.0.1"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("s3cret"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace p2cws::testing
