// Conflict clips through runner::ConflictSink (docs/ANALYTICS.md, "Clips and privacy"): a
// warning-level conflict gets clips/<id>.mp4 over its hand-computed window and its row's `clip`
// points at it; an advisory one gets neither; the size cap deleting a clip sets its row's `clip`
// to NULL. End to end: `p2cws run` on the demo leaves a readable clip for every warning-level
// conflict of conflicts.sqlite, with the frames of its window in events.jsonl.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"
#include "runner/conflict_sink.h"

namespace p2cws::runner {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> Query(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::string> rows;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return rows;
  }
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK) {
    while (sqlite3_step(s) == SQLITE_ROW) {
      std::string row;
      for (int i = 0; i < sqlite3_column_count(s); ++i) {
        if (i) row += "|";
        const unsigned char* t = sqlite3_column_text(s, i);
        row += t ? reinterpret_cast<const char*>(t) : "NULL";
      }
      rows.push_back(row);
    }
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return rows;
}

int Frames(const std::string& path) {
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) return -1;
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) ++n;
  return n;
}

core::WarningEvent Event(uint64_t id, core::EventKind kind, core::Level level, int64_t t_us) {
  core::WarningEvent e;
  e.kind = kind;
  e.conflict_id = id;
  e.t_us = t_us;
  e.pedestrian_id = 1;
  e.vehicle_id = 2;
  e.level = level;
  e.time_to_conflict_s = 2;
  return e;
}

// 15 s at 10 fps. Conflict 7: new at 5 s (advisory), warning from 6 s, cancel at 9 s -> its clip
// is t = 1 .. 12 s, 111 frames. Conflict 8: advisory only (11 .. 12 s) -> no clip.
void RunSynthetic(ConflictSink& sink) {
  RunInfo info;
  info.width_px = 160;
  info.height_px = 120;
  info.fps = 10;
  sink.Open(info);
  for (int i = 0; i <= 150; ++i) {
    ProcessedFrame p;
    p.frame.index = i;
    p.frame.t_us = static_cast<int64_t>(i) * 100000;
    p.frame.unix_us = kDefaultOfflineUnixStartUs + p.frame.t_us;
    p.frame.image_bgr = cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(i));
    p.result.frame_index = i;
    p.result.t_us = p.frame.t_us;
    p.result.unix_us = p.frame.unix_us;
    using core::EventKind;
    using core::Level;
    if (i == 50)
      p.result.warnings.push_back(Event(7, EventKind::kNew, Level::kAdvisory, p.frame.t_us));
    if (i == 60)
      p.result.warnings.push_back(Event(7, EventKind::kUpdate, Level::kWarning, p.frame.t_us));
    if (i == 90)
      p.result.warnings.push_back(Event(7, EventKind::kCancel, Level::kNone, p.frame.t_us));
    if (i == 110)
      p.result.warnings.push_back(Event(8, EventKind::kNew, Level::kAdvisory, p.frame.t_us));
    if (i == 120)
      p.result.warnings.push_back(Event(8, EventKind::kCancel, Level::kNone, p.frame.t_us));
    for (const auto& e : p.result.warnings)
      if (e.kind != EventKind::kCancel) p.result.active_warnings.push_back(e);
    sink.Write(p);
  }
  RunEnd end;
  end.last_t_us = 150 * 100000;
  end.last_unix_us = kDefaultOfflineUnixStartUs + end.last_t_us;
  sink.Close(end);
}

TEST(ConflictClips, WarningConflictGetsItsWindowAndTheRowPointsAtIt) {
  const std::string dir = ::testing::TempDir() + "/p2cws_conflict_clips";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db = dir + "/conflicts.sqlite";
  {
    ConflictSinkOptions o;
    o.store.path = db;
    o.store.truncate = true;
    o.clips.enabled = true;
    o.clips.block_when_full = true;
    ConflictSink sink(o);
    RunSynthetic(sink);
    nlohmann::json summary;
    sink.Summarise(&summary);
    EXPECT_EQ(summary["clips"]["finished"], 1) << summary.dump();
    EXPECT_EQ(summary["clips"]["frames_written"], 111) << summary.dump();
  }
  EXPECT_EQ(Query(db, "SELECT conflict_id, max_level, clip FROM conflicts ORDER BY conflict_id"),
            (std::vector<std::string>{"7|warning|clips/7.mp4", "8|advisory|NULL"}));
  EXPECT_EQ(Frames(dir + "/clips/7.mp4"), 111);
  EXPECT_FALSE(fs::exists(dir + "/clips/8.mp4"));

  // Started again on the same database with a cap smaller than the clip (serve's restart): the
  // clip goes, and its row no longer points at it.
  {
    ConflictSinkOptions o;
    o.store.path = db;
    o.clips.enabled = true;
    o.clips.max_total_megabytes = 1e-6;
    ConflictSink sink(o);
    RunInfo info;
    info.width_px = 160;
    info.height_px = 120;
    info.fps = 10;
    sink.Open(info);
    sink.Close(RunEnd{});
  }
  EXPECT_FALSE(fs::exists(dir + "/clips/7.mp4"));
  EXPECT_EQ(Query(db, "SELECT conflict_id, clip FROM conflicts ORDER BY conflict_id"),
            (std::vector<std::string>{"7|NULL", "8|NULL"}));
}

TEST(ConflictClips, ServeNamesCarryTheUnit) {
  ConflictSinkOptions o;
  o.clips.name_prefix = "rsu-7-";
  ConflictSink sink(o);
  EXPECT_EQ(sink.ClipName(42), "rsu-7-42.mp4");
  EXPECT_EQ(sink.ConflictOfClip("rsu-7-42.mp4").value_or(0), 42u);
  EXPECT_FALSE(sink.ConflictOfClip("rsu-8-42.mp4").has_value());
  EXPECT_FALSE(sink.ConflictOfClip("rsu-7-x.mp4").has_value());
}

std::string Src(const std::string& rel) { return std::string(P2CWS_SOURCE_DIR) + "/" + rel; }

TEST(ConflictClips, DemoRunLeavesAReadableClipForEveryWarningConflict) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string out = ::testing::TempDir() + "/p2cws_clips_demo";
  fs::remove_all(out);
  const auto r = p2cws::testing::RunP2cws(
      "run --input " + core::DemoVideo() + " --site " + Src("sites/vtest.yaml") +
          " --vehicle-reports " + Src("sites/vtest-obu.jsonl") + " --max-frames 300 --out " + out,
      /*with_stderr=*/true);
  ASSERT_EQ(r.status, 0) << r.out;
  // Each conflict's first warning-level event and its cancel (source time), from events.jsonl.
  struct Window {
    int64_t warn_us = -1, end_us = -1;
  };
  std::map<uint64_t, Window> want;
  std::ifstream ev(out + "/events.jsonl");
  for (std::string line; std::getline(ev, line);) {
    const auto e = nlohmann::json::parse(line);
    Window& w = want[e["conflict_id"].get<uint64_t>()];
    const int64_t t = e["t_us"].get<int64_t>();
    if ((e["level"] == "warning" || e["level"] == "imminent") && w.warn_us < 0) w.warn_us = t;
    if (e["kind"] == "cancel") w.end_us = t;
  }
  std::ifstream fr(out + "/frames.jsonl");
  std::vector<int64_t> frame_t;
  for (std::string line; std::getline(fr, line);)
    frame_t.push_back(nlohmann::json::parse(line)["t_us"].get<int64_t>());
  ASSERT_EQ(frame_t.size(), 300u);

  const std::string db = out + "/conflicts.sqlite";
  int clips = 0;
  for (const auto& [id, w] : want) {
    const auto row = Query(
        db, "SELECT max_level, clip FROM conflicts WHERE conflict_id = " + std::to_string(id));
    ASSERT_EQ(row.size(), 1u) << "conflict " << id;
    if (w.warn_us < 0) {
      EXPECT_EQ(row[0].substr(row[0].find('|') + 1), "NULL") << "advisory conflict " << id;
      continue;
    }
    ++clips;
    const std::string name = "clips/" + std::to_string(id) + ".mp4";
    EXPECT_EQ(row[0].substr(row[0].find('|') + 1), name);
    // From 5 s before the first warning to 3 s after the cancel (or the run's last frame).
    const int64_t from = w.warn_us - 5000000;
    const int64_t to = w.end_us >= 0 ? w.end_us + 3000000 : frame_t.back();
    const auto n = std::count_if(frame_t.begin(), frame_t.end(),
                                 [&](int64_t t) { return t >= from && t <= to; });
    EXPECT_EQ(Frames(out + "/" + name), n) << name;
  }
  EXPECT_GT(clips, 0) << "the demo has no warning-level conflict";
  std::ifstream sj(out + "/summary.json");
  const auto summary = nlohmann::json::parse(sj);
  EXPECT_EQ(summary["clips"]["finished"], clips) << summary["clips"].dump();
  EXPECT_EQ(summary["clips"]["dropped_queue_full"], 0);
  std::cout << "clips: " << summary["clips"].dump() << "\n";
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(out + "/clips"))
    files += e.path().extension() == ".mp4";
  EXPECT_EQ(files, static_cast<size_t>(clips));
}

}  // namespace
}  // namespace p2cws::runner
