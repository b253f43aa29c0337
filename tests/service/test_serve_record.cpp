// `p2cws serve` keeps the conflict record (docs/ANALYTICS.md): on the demo (vtest.avi, its site
// and scripted OBU car, offline, every frame) each conflict that ends is published once on
// `<prefix>/conflicts` (the row as JSON: every key of docs/schemas/conflict.schema.json) and
// stored in `analytics.db`; a second start on the same database continues the conflict ids.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/mqtt_test_util.h"
#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::MosquittoBroker;
using p2cws::testing::RecordingSubscriber;
using p2cws::testing::WaitFor;

// conflict_id -> the row as JSON with the columns the record carries.
std::map<int64_t, json> Rows(const std::string& path) {
  std::map<int64_t, json> rows;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << path << ": " << sqlite3_errmsg(db);
    sqlite3_close(db);
    return rows;
  }
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT * FROM conflicts", -1, &s, nullptr);
  while (s != nullptr && sqlite3_step(s) == SQLITE_ROW) {
    json row;
    for (int i = 0; i < sqlite3_column_count(s); ++i) {
      const std::string name = sqlite3_column_name(s, i);
      switch (sqlite3_column_type(s, i)) {
        case SQLITE_INTEGER:
          row[name] = sqlite3_column_int64(s, i);
          break;
        case SQLITE_FLOAT:
          row[name] = sqlite3_column_double(s, i);
          break;
        case SQLITE_NULL:
          row[name] = nullptr;
          break;
        default:
          row[name] = reinterpret_cast<const char*>(sqlite3_column_text(s, i));
      }
    }
    rows[row["conflict_id"].get<int64_t>()] = row;
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return rows;
}

std::vector<json> Records(RecordingSubscriber& sub, const std::string& topic) {
  std::vector<json> out;
  for (const auto& m : sub.Messages()) {
    if (m.topic == topic) out.push_back(json::parse(m.payload));
  }
  return out;
}

TEST(ServeRecord, ConflictsOnMqttEqualTheStoreAndIdsContinueAfterARestart) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string src = P2CWS_SOURCE_DIR;
  const std::string dir = ::testing::TempDir() + "/serve-record";
  std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
  MosquittoBroker broker;
  ASSERT_TRUE(broker.Start());
  RecordingSubscriber sub(broker.port(), "p2cws/rec/conflicts", "rec-conflicts");
  ASSERT_TRUE(WaitFor([&] { return sub.Subscribed() > 0; }, 5));
  const std::string cfg = dir + "/serve.yaml";
  std::ofstream(cfg) << "rsu_id: rec\n"
                     << "source: {uri: " << core::DemoVideo() << "}\n"
                     << "site: " << src << "/sites/vtest.yaml\n"
                     << "pipeline: {config: " << src << "/sites/vtest.yaml}\n"
                     << "vehicle_reports_file: " << src << "/sites/vtest-obu.jsonl\n"
                     << "http: {enabled: false}\n"
                     << "mqtt: {host: 127.0.0.1, port: " << broker.port() << "}\n"
                     << "runtime: {live: false, max_frames: 170}\n"
                     << "state_dir: " << dir << "/state\n"
                     << "analytics: {db: " << dir << "/record.sqlite, camera: west}\n";
  const std::string db = dir + "/record.sqlite";
  const std::string topic = "p2cws/rec/conflicts";
  const auto schema = json::parse(std::ifstream(src + "/docs/schemas/conflict.schema.json"));

  for (int start = 1; start <= 2; ++start) {
    const auto r = testing::RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
    ASSERT_EQ(r.status, 0) << r.out;
    const auto rows = Rows(db);
    // The demo's first 170 frames hold 3 conflicts, all ended by 16.4 s (the golden replay's
    // events.jsonl).
    ASSERT_EQ(rows.size(), 3u * start);
    ASSERT_TRUE(WaitFor([&] { return Records(sub, topic).size() >= 3u * start; }, 10));
    const auto records = Records(sub, topic);
    ASSERT_EQ(records.size(), 3u * start);  // once each: QoS 1 re-deliveries would show here
    std::set<int64_t> ids;
    for (const auto& rec : records) {
      const int64_t id = rec.at("conflict_id");
      ids.insert(id);
      ASSERT_TRUE(rows.count(id)) << rec.dump();
      const json& row = rows.at(id);
      // Every key of the schema, nothing else, and each value the row's.
      EXPECT_EQ(rec.size(), schema["required"].size()) << rec.dump();
      for (const auto& key : schema["required"]) {
        ASSERT_TRUE(rec.contains(key)) << key << " " << rec.dump();
        if (row[key].is_number_float()) {
          EXPECT_DOUBLE_EQ(rec[key].get<double>(), row[key].get<double>()) << key;
        } else {
          EXPECT_EQ(rec[key], row[key]) << key;
        }
      }
      EXPECT_EQ(rec["rsu_id"], "rec");
      EXPECT_EQ(rec["camera"], "west");
    }
    // The second start continues after the first's ids: 1..3, then 4..6.
    std::set<int64_t> want;
    for (int64_t i = 1; i <= 3 * start; ++i) want.insert(i);
    EXPECT_EQ(ids, want);
  }
}

}  // namespace
}  // namespace p2cws::service
