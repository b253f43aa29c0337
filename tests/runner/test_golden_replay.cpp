// The golden replay (docs/TESTING.md): `p2cws run` on the first 300 frames of vtest.avi with
// sites/vtest.yaml and the scripted OBU car, --no-video, must write frames.jsonl, events.jsonl
// and features.csv byte-identical to the recorded hashes — and `p2cws serve` in offline mode
// over the same file (its `record:` files, written by the same sinks) must write the same bytes.
//
// The hashes change only with a deliberate change of behaviour; regenerate them then (the
// commands are below) and say so in the commit. History:
//   * recorded before the layout / one-runner redesign (same bytes after it);
//   * boxes kept in double end to end (core::BoxTlwhPx; the tracker's filtered boxes were
//     rounded to float32 before the features): every file changed, by precision only — the
//     same 162 events (kinds, levels, conflict ids, times), the same tracks and pedestrians in
//     every frame, P(crossing) within 2e-6.
//   * core::Hypot (IEEE-exact sqrt(a² + b²)) instead of std::hypot, whose glibc version uses FMA
//     where the CPU has it and so differs between x86-64 and aarch64: every file changed in the
//     last digits only — the same 162 events and 300 frames, key for key; the largest change
//     5.7e-14 (a body_deg), 3.6e-15 in events.jsonl, 4.4e-16 in features.csv. The previous
//     hashes were reproduced first with std::hypot put back (the conflict store changes nothing).
//   * tentative pedestrians near roads, tracks started at high_score, static "persons" (issue 22
//     item 4, issue 26 item 4): detections identical in all 300 frames; the same 4 conflicts with
//     the same highest level (imminent), 165 events instead of 162 (3 more imminent updates:
//     conflict 2 first issued at 12.5 s instead of 12.6 s, conflict 3 at 14.0 s instead of 14.2
//     s); pedestrian rows 2044 -> 1835 (the litter bin static from 5 s after its track starts:
//     250 static track entries; 31 tentative rows); new keys `static` (tracks), `tentative`
//     (pedestrians, events). Recorded on a 2-vCPU AMD EPYC whose CPU reports AVX-512F
//     (`p2cws info`: avx512 selected), where the previous hashes did not reproduce before this
//     change either (frames.jsonl 80aaba8b… instead of 90e8d734…, events 07f77cc0…,
//     features 627cc230…, from the unchanged parent commit): these are that machine's.
//   * the vehicle's lane hypothesis in every event (issue 22: `maneuver`, `maneuver_p`):
//   events.jsonl
//     only — the same 165 events, byte-identical with the two keys removed (vtest's one lane has
//     no successor: every event is straight, p 1); frames.jsonl and features.csv unchanged.
//
//   build/p2cws run --input /usr/share/doc/opencv-doc/examples/data/vtest.avi \
//     --site sites/vtest.yaml --vehicle-reports sites/vtest-obu.jsonl --max-frames 300 \
//     --no-video --out /tmp/golden && sha256sum
//     /tmp/golden/{frames.jsonl,events.jsonl,features.csv}
//
// The numbers come from the models' float arithmetic on this project's kernels (docs/MODELS.md:
// ours and XNNPACK's, bit-identical, chosen per CPU): a CPU whose XNNPACK kernels differ (no
// AVX-512 on the CPU the hashes before 2026-12-25 were recorded on, AMD EPYC with AVX2 + FMA)
// gives other last digits: the hashes are of the machine class CI runs on, now AMD EPYC with
// AVX-512F (`p2cws info`: avx512 selected).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"

namespace {

constexpr const char* kFramesSha =
    "886934b42ed351033fd830d76e8b79d16bab30d435be13b9a3fc642619c103eb";
constexpr const char* kEventsSha =
    "0ad8cbe941c53c95020db98f626b2e5130ffa49d35f9f8b05497adfb86d3c267";
constexpr const char* kFeaturesSha =
    "7acb2bb983a024e62f2b6bf569b9f082d372423346813f3448d7150516bc4f2c";

std::string Sha256(const std::string& path) {
  const std::string cmd = "sha256sum '" + path + "' 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return "";
  char buf[65] = {};
  const size_t n = fread(buf, 1, 64, p);
  pclose(p);
  return std::string(buf, n);
}

void ExpectGolden(const std::string& dir) {
  // (Recorded on an AVX-512 CPU, see above: another XNNPACK kernel set differs in last digits.)
  EXPECT_EQ(Sha256(dir + "/frames.jsonl"), kFramesSha) << dir << "/frames.jsonl";
  EXPECT_EQ(Sha256(dir + "/events.jsonl"), kEventsSha) << dir << "/events.jsonl";
  EXPECT_EQ(Sha256(dir + "/features.csv"), kFeaturesSha) << dir << "/features.csv";
}

// The rows of one query, columns joined by '|', NULL as "NULL".
std::vector<std::string> Query(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::string> rows;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << db_path << ": " << sqlite3_errmsg(db);
    sqlite3_close(db);
    return rows;
  }
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
  }
  while (s != nullptr && sqlite3_step(s) == SQLITE_ROW) {
    std::string row;
    for (int i = 0; i < sqlite3_column_count(s); ++i) {
      const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(s, i));
      row += std::string(i ? "|" : "") + (t != nullptr ? t : "NULL");
    }
    rows.push_back(row);
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return rows;
}

// The conflict record against the events it was made from (docs/ANALYTICS.md): one row per
// conflict id of events.jsonl, from its `new` to its `cancel` (UNIX ms: the first frame's time,
// which `run` sets to 2026-01-01T00:00:00Z and `serve` takes from the clock, + video time), with
// the highest level; and the 15-minute count of pedestrians equal to the distinct pedestrian
// tracks of frames.jsonl.
void ExpectConflictsMatchEvents(const std::string& dir, const std::string& db,
                                const std::string& rsu, int64_t unix0_ms = -1) {
  const auto first = Query(db, "SELECT updated_unix_ms FROM cameras");
  ASSERT_EQ(first.size(), 1u) << db;
  if (unix0_ms >= 0) EXPECT_EQ(first[0], std::to_string(unix0_ms));
  const int64_t kUnix0Ms = std::stoll(first[0]);
  const std::vector<std::string> level_names = {"none", "advisory", "warning", "imminent"};
  struct Seen {
    int64_t start = -1, end = -1;
    int level = 0;
    int64_t ped = -1, veh = -1;
  };
  std::map<uint64_t, Seen> want;
  std::ifstream ev(dir + "/events.jsonl");
  for (std::string line; std::getline(ev, line);) {
    const auto e = nlohmann::json::parse(line);
    Seen& s = want[e["conflict_id"].get<uint64_t>()];
    const int64_t ms = kUnix0Ms + e["t_us"].get<int64_t>() / 1000;
    if (e["kind"] == "new") s.start = ms;
    if (e["kind"] == "cancel") s.end = ms;
    for (int l = 0; l < 4; ++l) {
      if (e["level"] == level_names[l]) s.level = std::max(s.level, l);
    }
    s.ped = e["pedestrian"]["id"];
    s.veh = e["vehicle"]["id"];
  }
  ASSERT_FALSE(want.empty());
  std::vector<std::string> expected;
  expected.reserve(want.size());
  for (const auto& [id, s] : want) {
    expected.push_back(rsu + "|" + std::to_string(id) + "|" + std::to_string(s.ped) + "|" +
                       std::to_string(s.veh) + "|" + std::to_string(s.start) + "|" +
                       std::to_string(s.end) + "|" + level_names[s.level]);
  }
  EXPECT_EQ(Query(db,
                  "SELECT rsu_id, conflict_id, pedestrian_id, vehicle_id, start_unix_ms, "
                  "end_unix_ms, max_level FROM conflicts ORDER BY conflict_id"),
            expected)
      << db;
  // Samples every 100 ms of each conflict's life, the first at its start.
  for (const auto& [id, s] : want) {
    const auto n = Query(db,
                         "SELECT count(*), min(t_unix_ms) FROM conflict_samples WHERE "
                         "conflict_id = " +
                             std::to_string(id));
    ASSERT_EQ(n.size(), 1u);
    const int64_t count = std::stoll(n[0].substr(0, n[0].find('|')));
    EXPECT_NEAR(count, (s.end - s.start) / 100.0, 2) << "conflict " << id;
    EXPECT_EQ(n[0].substr(n[0].find('|') + 1), std::to_string(s.start)) << "conflict " << id;
  }
  std::set<int64_t> pedestrians;
  std::ifstream fr(dir + "/frames.jsonl");
  for (std::string line; std::getline(fr, line);) {
    const auto frame = nlohmann::json::parse(line);
    for (const auto& p : frame["pedestrians"]) pedestrians.insert(p["track_id"].get<int64_t>());
  }
  const auto counts =
      Query(db, "SELECT bucket_unix_ms, pedestrians FROM counts_15min WHERE crosswalk_id = ''");
  const int64_t bucket = kUnix0Ms / 900000 * 900000;
  if (counts.size() == 1) {  // (a clock-stamped serve run may straddle a 15-minute boundary)
    EXPECT_EQ(counts[0], std::to_string(bucket) + "|" + std::to_string(pedestrians.size()));
  } else {
    EXPECT_EQ(counts.size(), 2u);
  }
  EXPECT_EQ(Query(db,
                  "SELECT camera, width_px, height_px, image_jpeg IS NOT NULL, px_to_m IS NOT "
                  "NULL FROM cameras"),
            std::vector<std::string>{"main|768|576|1|1"});
}

std::string Src(const std::string& rel) { return std::string(P2CWS_SOURCE_DIR) + "/" + rel; }

TEST(GoldenReplay, RunIsByteIdentical) {
  P2CWS_REQUIRE_VIDEO(p2cws::core::DemoVideo());
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string out = ::testing::TempDir() + "/golden-run";
  const auto r = p2cws::testing::RunP2cws("run --input " + p2cws::core::DemoVideo() + " --site " +
                                              Src("sites/vtest.yaml") + " --vehicle-reports " +
                                              Src("sites/vtest-obu.jsonl") +
                                              " --max-frames 300 --no-video --out " + out,
                                          /*with_stderr=*/true);
  ASSERT_EQ(r.status, 0) << r.out;
  ExpectGolden(out);
  ExpectConflictsMatchEvents(out, out + "/conflicts.sqlite", "offline", 1767225600000);
}

// `serve` on the same file, offline (every frame, in order), with its `record:` files: the
// same runner and sinks as `run`, so the same bytes.
TEST(GoldenReplay, ServeOfflineEqualsRun) {
  P2CWS_REQUIRE_VIDEO(p2cws::core::DemoVideo());
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string dir = ::testing::TempDir() + "/golden-serve";
  std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
  const std::string cfg = dir + "/serve.yaml";
  std::ofstream(cfg) << "rsu_id: golden\n"
                     << "source: {uri: " << p2cws::core::DemoVideo() << "}\n"
                     << "site: " << Src("sites/vtest.yaml") << "\n"
                     << "pipeline: {config: " << Src("sites/vtest.yaml") << "}\n"
                     << "vehicle_reports_file: " << Src("sites/vtest-obu.jsonl") << "\n"
                     << "http: {enabled: false}\n"
                     << "runtime: {live: false, max_frames: 300}\n"
                     << "record: {dir: " << dir << "/out}\n"
                     << "analytics: {db: " << dir << "/conflicts.sqlite}\n";
  const auto r = p2cws::testing::RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
  ASSERT_EQ(r.status, 0) << r.out;
  ExpectGolden(dir + "/out");
  ExpectConflictsMatchEvents(dir + "/out", dir + "/conflicts.sqlite", "golden");
}

}  // namespace
