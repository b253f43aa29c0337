// The dashboard's conflict history in-process (service/dashboard.h, docs/SERVICE.md "Conflict
// history"): /api/conflicts' filters and parameter errors on a database with the documented
// schema (tests/report/report_test_db.h), /clips/ name validation and traversal attempts, byte
// ranges, and /report (regenerated at most once per interval, its figures served).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "http_test_util.h"
#include "report/report_test_db.h"
#include "service/dashboard.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::HttpReply;
using p2cws::testing::HttpRequest;
using p2cws::testing::kHourMs;
using p2cws::testing::kJan1Ms;
using p2cws::testing::RawHttp;
using p2cws::testing::TestConflict;
using p2cws::testing::TestDb;
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string Header(const HttpReply& r, const std::string& name) {
  const std::regex re("\r\n" + name + ": ([^\r]*)", std::regex::icase);
  std::smatch m;
  return std::regex_search(r.head, m, re) ? m[1].str() : std::string("(absent)");
}

// A file of `n` bytes whose every byte says where it is.
std::string Pattern(size_t n) {
  std::string s(n, '\0');
  for (size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 7 + i / 256) & 0xff);
  return s;
}

constexpr size_t kClipBytes = 300000;  // several of the server's 64 KiB reads

// Four conflicts an hour apart from 01:00 (ids 1-4):
//   1 warning cw1, 2 advisory cw2, 3 imminent cw1 with a clip, 4 imminent on no crosswalk.
struct History {
  std::string dir, db, state;
  std::unique_ptr<TestDb> tdb;
  std::unique_ptr<Dashboard> d;
  explicit History(const std::string& name, DashboardConfig c = {}) {
    dir = ::testing::TempDir() + "/history-" + std::to_string(getpid()) + "-" + name;
    fs::remove_all(dir);
    fs::create_directories(dir + "/clips");
    db = dir + "/conflicts.sqlite";
    state = dir + "/state";
    tdb = std::make_unique<TestDb>(db);
    const char* levels[] = {"warning", "advisory", "imminent", "imminent"};
    const char* crosswalks[] = {"cw1", "cw2", "cw1", nullptr};
    for (int i = 0; i < 4; ++i) {
      TestConflict t;
      t.conflict_id = i + 1;
      t.start_unix_ms = kJan1Ms + (i + 1) * kHourMs;
      t.max_level = levels[i];
      t.crosswalk_id = crosswalks[i] ? std::optional<std::string>(crosswalks[i]) : std::nullopt;
      if (i == 2) t.clip = "clips/rsu-a-3.mp4";
      tdb->AddConflict(t);
    }
    std::ofstream(dir + "/clips/rsu-a-3.mp4", std::ios::binary) << Pattern(kClipBytes);
    Start(std::move(c));
  }
  void Start(DashboardConfig c) {
    c.port = 0;
    c.token_file = dir + "/token";
    c.analytics_db = db;
    c.state_dir = state;
    d = Dashboard::Start(c, nullptr, nullptr);
  }
  HttpReply Get(const std::string& target, const std::vector<std::string>& headers = {}) const {
    return RawHttp(d->Port(), HttpRequest("GET", target, "127.0.0.1", headers));
  }
  // The conflict ids of /api/conflicts?QUERY, in the order given; `total` set.
  std::vector<int64_t> Ids(const std::string& query, int64_t* total = nullptr) const {
    const HttpReply r = Get("/api/conflicts" + query);
    EXPECT_EQ(r.status, 200) << query << " " << r.body;
    std::vector<int64_t> ids;
    const json j = json::parse(r.body, nullptr, false);
    if (j.is_discarded()) return ids;
    for (const auto& c : j["conflicts"]) ids.push_back(c["conflict_id"]);
    if (total) *total = j["total"];
    return ids;
  }
};

using Ids = std::vector<int64_t>;

TEST(History, ConflictsNewestFirstWithEveryColumn) {
  History h("columns");
  const HttpReply r = h.Get("/api/conflicts");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(Header(r, "Content-Type"), "application/json");
  const json j = json::parse(r.body);
  EXPECT_EQ(j["total"], 4);
  ASSERT_EQ(j["conflicts"].size(), 4u);
  EXPECT_EQ(h.Ids(""), (Ids{4, 3, 2, 1}));
  const json& c3 = j["conflicts"][1];
  // Every column of the schema (22) and the clip's URL; the loader's `source` (a local path) not.
  EXPECT_EQ(c3.size(), 23u) << c3.dump();
  for (const char* col : {"rsu_id",
                          "conflict_id",
                          "camera",
                          "crosswalk_id",
                          "lane_id",
                          "maneuver",
                          "pedestrian_id",
                          "vehicle_id",
                          "vehicle_source",
                          "vehicle_class",
                          "start_unix_ms",
                          "end_unix_ms",
                          "max_level",
                          "min_ttc_s",
                          "pet_s",
                          "min_distance_m",
                          "vehicle_speed_mps",
                          "pedestrian_speed_mps",
                          "p_cross_max",
                          "point_x_m",
                          "point_y_m",
                          "clip"}) {
    EXPECT_TRUE(c3.contains(col)) << col;
  }
  EXPECT_EQ(c3["start_unix_ms"], kJan1Ms + 3 * kHourMs);
  EXPECT_EQ(c3["end_unix_ms"], kJan1Ms + 3 * kHourMs + 3000);
  EXPECT_EQ(c3["max_level"], "imminent");
  EXPECT_EQ(c3["lane_id"], "lane1");
  EXPECT_DOUBLE_EQ(c3["vehicle_speed_mps"].get<double>(), 11.1);
  EXPECT_EQ(c3["clip"], "clips/rsu-a-3.mp4");
  EXPECT_EQ(c3["clip_url"], "/clips/rsu-a-3.mp4");
  EXPECT_TRUE(j["conflicts"][0]["crosswalk_id"].is_null());
  EXPECT_TRUE(j["conflicts"][0]["clip_url"].is_null());
  EXPECT_EQ(r.body.find(h.dir), std::string::npos) << "no local path in the answer";
}

TEST(History, ConflictFilters) {
  History h("filters");
  // from included: conflict 2 starts at exactly 02:00.
  EXPECT_EQ(h.Ids("?from=2026-01-01T02:00"), (Ids{4, 3, 2}));
  EXPECT_EQ(h.Ids("?from=2026-01-01T02:00:01Z"), (Ids{4, 3}));
  // to excluded: conflict 3 starts at exactly 03:00.
  EXPECT_EQ(h.Ids("?to=2026-01-01T03:00:00Z"), (Ids{2, 1}));
  EXPECT_EQ(h.Ids("?from=2026-01-01T02:00&to=2026-01-01T03:00"), (Ids{2}));
  EXPECT_EQ(h.Ids("?from=2026-01-02"), (Ids{}));
  EXPECT_EQ(h.Ids("?min_level=advisory"), (Ids{4, 3, 2, 1}));
  EXPECT_EQ(h.Ids("?min_level=warning"), (Ids{4, 3, 1}));
  EXPECT_EQ(h.Ids("?min_level=imminent"), (Ids{4, 3}));
  EXPECT_EQ(h.Ids("?crosswalk=cw1"), (Ids{3, 1}));
  EXPECT_EQ(h.Ids("?crosswalk=cw9"), (Ids{}));
  EXPECT_EQ(h.Ids("?crosswalk=cw1&min_level=imminent"), (Ids{3}));
  int64_t total = -1;
  EXPECT_EQ(h.Ids("?limit=1", &total), (Ids{4}));
  EXPECT_EQ(total, 4) << "total counts every match, not only those sent";
  EXPECT_EQ(h.Ids("?limit=2&min_level=warning", &total), (Ids{4, 3}));
  EXPECT_EQ(total, 3);
  EXPECT_EQ(h.Ids("?limit=1000"), (Ids{4, 3, 2, 1}));
}

TEST(History, BadParametersAre400NamingThem) {
  History h("bad");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"?from=yesterday", "from"},
      {"?from=2026-01-01T08:00:00%2B02:00", "from"},  // an offset: UTC only
      {"?to=2026-13-01", "to"},
      {"?from=2026-01-01T03:00&to=2026-01-01T03:00", "to"},  // empty range
      {"?min_level=high", "min_level"},
      {"?min_level=", "min_level"},
      {"?crosswalk=", "crosswalk"},
      {"?limit=0", "limit"},
      {"?limit=1001", "limit"},
      {"?limit=-1", "limit"},
      {"?limit=ten", "limit"},
      {"?limit=99999999999999999999", "limit"},
      {"?limit=5&limit=6", "limit"},
      {"?level=warning", "level"},  // unknown: a typo is not silently ignored
  };
  for (const auto& [query, param] : cases) {
    const HttpReply r = h.Get("/api/conflicts" + query);
    EXPECT_EQ(r.status, 400) << query;
    const json j = json::parse(r.body, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << query << " " << r.body;
    EXPECT_EQ(j.value("parameter", ""), param) << query;
    EXPECT_NE(j.value("error", "").find("'" + param + "'"), std::string::npos) << j.dump();
  }
}

TEST(History, DefaultLimitIs200) {
  History h("limit");
  for (int i = 0; i < 205; ++i) {
    TestConflict t;
    t.conflict_id = 100 + i;
    t.start_unix_ms = kJan1Ms + 10 * kHourMs + i * 1000;
    h.tdb->AddConflict(t);
  }
  int64_t total = 0;
  const Ids ids = h.Ids("", &total);
  EXPECT_EQ(ids.size(), 200u);
  EXPECT_EQ(total, 209);
  EXPECT_EQ(ids.front(), 304);  // the newest
}

TEST(History, ClipIsServedWholeAndByRange) {
  History h("clip");
  const std::string bytes = Pattern(kClipBytes);
  const HttpReply all = h.Get("/clips/rsu-a-3.mp4");
  ASSERT_EQ(all.status, 200);
  EXPECT_EQ(Header(all, "Content-Type"), "video/mp4");
  EXPECT_EQ(Header(all, "Accept-Ranges"), "bytes");
  EXPECT_EQ(Header(all, "Content-Length"), std::to_string(kClipBytes));
  EXPECT_TRUE(all.body == bytes) << "the whole file, byte for byte (" << all.body.size() << ")";

  struct Case {
    std::string range;
    size_t first, last;
  };
  for (const Case& c : {Case{"bytes=100-199", 100, 199}, Case{"bytes=0-0", 0, 0},
                        Case{"bytes=65530-200000", 65530, 200000},  // across read chunks
                        Case{"bytes=299990-", 299990, kClipBytes - 1},
                        Case{"bytes=-5", kClipBytes - 5, kClipBytes - 1},
                        Case{"bytes=100000-999999", 100000, kClipBytes - 1},  // end clamped
                        Case{"bytes=0-", 0, kClipBytes - 1}}) {
    const HttpReply r = h.Get("/clips/rsu-a-3.mp4", {"Range: " + c.range});
    ASSERT_EQ(r.status, 206) << c.range;
    EXPECT_EQ(Header(r, "Content-Range"), "bytes " + std::to_string(c.first) + "-" +
                                              std::to_string(c.last) + "/" +
                                              std::to_string(kClipBytes))
        << c.range;
    EXPECT_EQ(Header(r, "Content-Length"), std::to_string(c.last - c.first + 1)) << c.range;
    EXPECT_TRUE(r.body == bytes.substr(c.first, c.last - c.first + 1))
        << c.range << ": " << r.body.size() << " bytes";
    EXPECT_EQ(Header(r, "Content-Type"), "video/mp4");
  }
  for (const char* bad : {"bytes=300000-", "bytes=400000-500000", "bytes=0-1,5-6", "bytes=-0"}) {
    const HttpReply r = h.Get("/clips/rsu-a-3.mp4", {std::string("Range: ") + bad});
    EXPECT_EQ(r.status, 416) << bad << " " << r.head;
    EXPECT_EQ(Header(r, "Content-Range"), "bytes */" + std::to_string(kClipBytes)) << bad;
  }
  std::ofstream(h.dir + "/clips/rsu-a-4.webm", std::ios::binary) << "webm";
  const HttpReply webm = h.Get("/clips/rsu-a-4.webm");
  EXPECT_EQ(webm.status, 200);
  EXPECT_EQ(Header(webm, "Content-Type"), "video/webm");
  EXPECT_EQ(webm.body, "webm");
}

TEST(History, ClipNamesAndTraversalAttemptsAre404) {
  History h("traversal");
  const std::string secret = "SECRET-BYTES-outside-the-clips-folder";
  std::ofstream(h.dir + "/secret.mp4") << secret;
  fs::create_symlink(h.dir + "/secret.mp4", h.dir + "/clips/outside.mp4");
  fs::create_symlink(h.dir + "/clips/rsu-a-3.mp4", h.dir + "/clips/inside.mp4");
  fs::create_directories(h.dir + "/clips/folder.mp4");
  const std::string longest(128, 'a'), too_long(129, 'a');
  std::ofstream(h.dir + "/clips/" + longest + ".mp4") << "ok";
  EXPECT_EQ(h.Get("/clips/" + longest + ".mp4").status, 200) << "128 characters are allowed";
  for (const std::string& target : std::vector<std::string>{"/clips/../secret.mp4",
                                                            "/clips/%2e%2e/secret.mp4",
                                                            "/clips/%2e%2e%2fsecret.mp4",
                                                            "/clips/..%2Fsecret.mp4",
                                                            "/clips/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
                                                            "/clips/..%2f..%2f..%2fetc%2fpasswd",
                                                            "/clips//etc/passwd",
                                                            "/clips/%2Fetc%2Fpasswd",
                                                            "/clips/" + h.dir + "/secret.mp4",
                                                            "/clips/outside.mp4",
                                                            "/clips/inside.mp4",
                                                            "/clips/folder.mp4",
                                                            "/clips/rsu-a-3.mp4%00.txt",
                                                            "/clips/rsu-a-3.MP4",
                                                            "/clips/rsu-a-3.mp4.txt",
                                                            "/clips/rsu%20a.mp4",
                                                            "/clips/.mp4",
                                                            "/clips/" + too_long + ".mp4",
                                                            "/clips/rsu-a-3",
                                                            "/clips/",
                                                            "/clips/missing.mp4",
                                                            "/clips/rsu-a-3.avi",
                                                            "/clips/..",
                                                            "/clips/sub/rsu-a-3.mp4"}) {
    const HttpReply r = h.Get(target);
    EXPECT_EQ(r.status, 404) << target;
    EXPECT_EQ(r.body.find("SECRET"), std::string::npos) << target;
    EXPECT_EQ(r.body.find("root:"), std::string::npos) << target;
  }
}

TEST(History, ReportIsRegeneratedAtMostOncePerIntervalAndItsFiguresServed) {
  History h("report");
  const HttpReply page = h.Get("/report");
  ASSERT_EQ(page.status, 200) << page.body;
  EXPECT_EQ(Header(page, "Content-Type"), "text/html; charset=utf-8");
  const std::string on_disk = Slurp(h.state + "/report/report.html");
  ASSERT_FALSE(on_disk.empty()) << "written into <state_dir>/report/";
  EXPECT_NE(page.body.find("<base href=\"/report/\">"), std::string::npos);
  // The report's clip link (relative to its folder on disk) becomes the /clips/ route.
  EXPECT_NE(page.body.find("href=\"/clips/rsu-a-3.mp4\""), std::string::npos);
  // Every figure of the page is served with its bytes and type.
  const std::regex img("<img src=\"([^\"]+)\"");
  int figures = 0;
  for (std::sregex_iterator it(page.body.begin(), page.body.end(), img), end; it != end; ++it) {
    const std::string name = (*it)[1];
    const HttpReply f = h.Get("/report/" + name);
    EXPECT_EQ(f.status, 200) << name;
    EXPECT_TRUE(f.body == Slurp(h.state + "/report/" + name)) << name;
    EXPECT_EQ(Header(f, "Content-Type"), name.size() > 4 && name.substr(name.size() - 4) == ".svg"
                                             ? "image/svg+xml"
                                             : "image/png")
        << name;
    ++figures;
  }
  EXPECT_GE(figures, 6) << "the charts (a)-(e) at least";
  for (const char* bad :
       {"/report/report.html", "/report/../conflicts.sqlite", "/report/%2e%2e%2fconflicts.sqlite",
        "/report/missing.svg", "/report/x.jpg", "/report/"}) {
    EXPECT_EQ(h.Get(bad).status, 404) << bad;
  }
  // Within the interval (60 s) a new conflict does not rewrite the report...
  TestConflict t;
  t.conflict_id = 5;
  t.start_unix_ms = kJan1Ms + 5 * kHourMs;
  t.max_level = "advisory";
  h.tdb->AddConflict(t);
  const auto written = fs::last_write_time(h.state + "/report/report.html");
  EXPECT_EQ(h.Get("/report").body, page.body);
  EXPECT_EQ(fs::last_write_time(h.state + "/report/report.html"), written);
  // ...with the interval over (a dashboard whose interval is 0) it does.
  DashboardConfig c;
  c.report_min_interval_s = 0;
  h.d.reset();
  h.Start(c);
  const HttpReply again = h.Get("/report");
  ASSERT_EQ(again.status, 200);
  EXPECT_NE(again.body, page.body);
  EXPECT_NE(fs::last_write_time(h.state + "/report/report.html"), written);
}

TEST(History, WithoutAStoreTheRoutesSayNotAvailable) {
  const std::string dir = ::testing::TempDir() + "/history-none-" + std::to_string(getpid());
  DashboardConfig c;
  c.port = 0;
  c.token_file = dir + "/token";
  auto d = Dashboard::Start(c, nullptr, nullptr);
  auto get = [&](const std::string& t) {
    return RawHttp(d->Port(), HttpRequest("GET", t, "localhost"));
  };
  const HttpReply page = get("/history");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("/api/conflicts"), std::string::npos);
  EXPECT_EQ(get("/api/conflicts").status, 503);
  EXPECT_EQ(get("/report").status, 503);
  EXPECT_EQ(get("/clips/a.mp4").status, 404);
  // A store configured but not there yet (serve creates it once the pipeline starts): 503.
  c.analytics_db = dir + "/absent.sqlite";
  c.state_dir = dir + "/state";
  d = Dashboard::Start(c, nullptr, nullptr);
  EXPECT_EQ(get("/api/conflicts").status, 503);
  EXPECT_FALSE(fs::exists(c.analytics_db)) << "read-only: never created";
  // The Host allow-list covers the new routes too.
  EXPECT_EQ(RawHttp(d->Port(), HttpRequest("GET", "/api/conflicts", "evil.test")).status, 421);
  EXPECT_EQ(RawHttp(d->Port(), HttpRequest("GET", "/clips/a.mp4", "evil.test")).status, 421);
}

}  // namespace
}  // namespace p2cws::service
