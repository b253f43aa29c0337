// The dashboard's HTTP boundary in-process (service/dashboard.h, http_front.h, http_policy.h):
// the Host allow-list on every route, the Origin / Content-Type / token checks of POST
// /api/site, the token file, nesting bounds, the site check hook, no directory in /api/site,
// and the slow-client defence (8 and 64 connections dribbling their heads, slow bodies,
// oversized heads, per-client caps) while /healthz and /metrics keep answering.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "http_test_util.h"
#include "service/dashboard.h"
#include "service/http_policy.h"
#include "site/site.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::HttpReply;
using p2cws::testing::HttpRequest;
using p2cws::testing::RawHttp;
using p2cws::testing::SlowClient;
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

const char* kSite =
    "name: http-test\nimage_size_px: [768, 576]\ncrosswalks:\n  - id: cw1\n"
    "    entrance_px: [[310, 330], [420, 325]]\nlanes:\n  - id: l1\n"
    "    centerline_px: [[100, 500], [700, 500]]\n";

struct TestDashboard {
  std::string dir, site, token_file, token;
  std::unique_ptr<Dashboard> d;
  int port = 0;
  explicit TestDashboard(const std::string& name, DashboardConfig c = {}) {
    dir = ::testing::TempDir() + "/http-" + std::to_string(getpid()) + "-" + name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    site = dir + "/site.yaml";
    std::ofstream(site) << kSite;
    token_file = dir + "/state/dashboard.token";
    c.port = 0;
    c.site_path = site;
    c.token_file = token_file;
    c.allowed_hosts = {"rsu.test", "proxy.test:8443"};
    d = Dashboard::Start(
        c,
        [] {
          return json{{"healthy", true}, {"reasons", json::array()}};
        },
        [] { return std::string("p2cws_up 1\n"); });
    port = d->Port();
    if (c.auth_enabled) token = Slurp(token_file).substr(0, 64);
  }
  std::string Host() const { return "127.0.0.1:" + std::to_string(port); }
  HttpReply Get(const std::string& path, const std::string& host) const {
    return RawHttp(port, HttpRequest("GET", path, host));
  }
  HttpReply Post(const std::string& path, const std::vector<std::string>& headers,
                 const std::string& body) const {
    return RawHttp(port, HttpRequest("POST", path, Host(), headers, body));
  }
};

TEST(HttpPolicy, HostAllowList) {
  const auto a = AllowedHosts("127.0.0.1", {"rsu.test", "proxy.test:8443"});
  for (const char* ok : {"127.0.0.1", "127.0.0.1:8080", "localhost", "LOCALHOST:8080", "localhost.",
                         "[::1]", "[::1]:8080", "rsu.test", "Rsu.Test:8080", "proxy.test:8443"}) {
    EXPECT_TRUE(HostAllowed(ok, a, 8080)) << ok;
  }
  for (const char* bad :
       {"", "evil.example", "evil.example:8080", "127.0.0.1:8081", "127.0.0.2",
        "localhost.evil.example", "rsu.test:9999", "proxy.test", "::1", "[::1",
        "127.0.0.1:", "127.0.0.1:80800", "rsu.test@evil", "127.0.0.1 :8080", "127.0.0.1/x"}) {
    EXPECT_FALSE(HostAllowed(bad, a, 8080)) << bad;
  }
  EXPECT_EQ(AllowedHosts("0.0.0.0", {}),
            (std::vector<std::string>{"localhost", "127.0.0.1", "[::1]"}));
  EXPECT_TRUE(HostAllowed("[fe80::1]:8080", AllowedHosts("fe80::1", {}), 8080));
}

TEST(HttpPolicy, OriginContentTypeAndToken) {
  const auto a = AllowedHosts("127.0.0.1", {});
  EXPECT_TRUE(OriginAllowed("http://127.0.0.1:8080", a, 8080));
  EXPECT_TRUE(OriginAllowed("https://localhost", a, 8080));
  for (const char* bad : {"null", "http://evil.example", "http://127.0.0.1:9", "file://",
                          "ftp://127.0.0.1", "http://127.0.0.1:8080/x", "127.0.0.1:8080"}) {
    EXPECT_FALSE(OriginAllowed(bad, a, 8080)) << bad;
  }
  EXPECT_TRUE(IsJsonContentType("application/json"));
  EXPECT_TRUE(IsJsonContentType("Application/JSON; charset=utf-8"));
  for (const char* bad : {"", "text/plain", "application/x-www-form-urlencoded",
                          "multipart/form-data; boundary=x", "application/jsonp"}) {
    EXPECT_FALSE(IsJsonContentType(bad)) << bad;
  }
  EXPECT_EQ(BearerToken("Bearer abc"), "abc");
  EXPECT_EQ(BearerToken("bearer  abc "), "abc");
  EXPECT_EQ(BearerToken("Basic abc"), "");
  EXPECT_TRUE(TokensEqual("abc", "abc"));
  EXPECT_FALSE(TokensEqual("abc", "abd"));
  EXPECT_FALSE(TokensEqual("abc", "abcd"));
  EXPECT_FALSE(TokensEqual("", ""));
}

TEST(HttpPolicy, TokenFileIsCreatedPrivateAndChecked) {
  const std::string dir = ::testing::TempDir() + "/token-test-" + std::to_string(getpid());
  fs::remove_all(dir);
  const std::string path = dir + "/sub/dashboard.token";
  bool created = false;
  const std::string t = LoadOrCreateToken(path, &created);
  EXPECT_TRUE(created);
  EXPECT_EQ(t.size(), 64u);
  EXPECT_EQ(t.find_first_not_of("0123456789abcdef"), std::string::npos);
  struct stat st {};
  stat(path.c_str(), &st);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  stat((dir + "/sub").c_str(), &st);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_EQ(LoadOrCreateToken(path, &created), t);
  EXPECT_FALSE(created);
  chmod(path.c_str(), 0640);
  try {
    LoadOrCreateToken(path, &created);
    ADD_FAILURE() << "a group-readable token file was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": readable or writable by group or others"),
              std::string::npos)
        << e.what();
  }
  chmod(path.c_str(), 0600);
  std::ofstream(path) << "short\n";
  EXPECT_THROW(LoadOrCreateToken(path, &created), std::exception);
  // The dashboard refuses to start with it, naming the config key.
  chmod(path.c_str(), 0644);
  DashboardConfig c;
  c.port = 0;
  c.token_file = path;
  c.config_file = "svc.yaml";
  try {
    Dashboard::Start(c, nullptr, nullptr);
    ADD_FAILURE() << "started with a world-readable token";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("svc.yaml: http.auth.token_file: " + path),
              std::string::npos)
        << e.what();
  }
}

TEST(Dashboard, EveryRouteChecksTheHost) {
  TestDashboard t("host");
  for (const char* path : {"/", "/editor", "/frame.jpg?raw=1", "/stream.mjpg", "/api/state",
                           "/api/site", "/metrics", "/healthz", "/no-such-route"}) {
    const HttpReply r = t.Get(path, "evil.example");
    EXPECT_EQ(r.status, 421) << path;
    EXPECT_EQ(r.body.find("cw1"), std::string::npos) << path << ": leaked content";
    EXPECT_EQ(t.Get(path, "evil.example:" + std::to_string(t.port)).status, 421) << path;
  }
  EXPECT_EQ(RawHttp(t.port, HttpRequest("POST", "/api/site", "evil.example",
                                        {"Content-Type: application/json"}, "{}"))
                .status,
            421);
  for (const std::string& host :
       {t.Host(), std::string("localhost"), "[::1]:" + std::to_string(t.port),
        std::string("rsu.test"), std::string("proxy.test:8443")}) {
    EXPECT_EQ(t.Get("/healthz", host).status, 200) << host;
  }
  EXPECT_EQ(t.Get("/healthz", "127.0.0.1:1").status, 421) << "another port";
  EXPECT_EQ(t.Get("/healthz", "").status, 400) << "no Host (RFC 9112 §3.2)";
  EXPECT_EQ(
      RawHttp(t.port, "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nHost: evil.example\r\n\r\n")
          .status,
      400)
      << "two Host headers";
}

TEST(Dashboard, CrossOriginAndUnauthenticatedPostsChangeNothing) {
  TestDashboard t("csrf");
  const std::string before = Slurp(t.site);
  const std::string wipe = R"({"crosswalks":null,"lanes":null})";
  struct Case {
    std::vector<std::string> headers;
    std::string target;
    int status;
    std::string why;
  };
  const std::string auth = "Authorization: Bearer " + t.token;
  for (const Case& c : std::vector<Case>{
           {{"Content-Type: text/plain", "Origin: http://evil.example"},
            "/api/site",
            415,
            "no-cors text/plain from another origin"},
           {{"Content-Type: text/plain", auth}, "/api/site", 415, "text/plain even with token"},
           {{"Content-Type: application/x-www-form-urlencoded"}, "/api/site", 415, "a form"},
           {{}, "/api/site", 415, "no Content-Type"},
           {{"Content-Type: application/json", "Origin: http://evil.example", auth},
            "/api/site",
            403,
            "another origin"},
           {{"Content-Type: application/json", "Origin: null", auth},
            "/api/site",
            403,
            "opaque origin"},
           {{"Content-Type: application/json", "Sec-Fetch-Site: cross-site", auth},
            "/api/site",
            403,
            "cross-site fetch"},
           {{"Content-Type: application/json", "Origin: http://evil.example"},
            "/api/site?dry_run=1",
            403,
            "dry run from another origin"},
           {{"Content-Type: application/json"}, "/api/site", 401, "no token"},
           {{"Content-Type: application/json", "Authorization: Bearer " + std::string(64, '0')},
            "/api/site",
            401,
            "wrong token"},
           {{"Content-Type: application/json", "Authorization: Basic " + t.token},
            "/api/site",
            401,
            "not a bearer token"},
       }) {
    const HttpReply r = t.Post(c.target, c.headers, wipe);
    EXPECT_EQ(r.status, c.status) << c.why << ": " << r.body;
    EXPECT_EQ(Slurp(t.site), before) << c.why << ": the site changed";
  }
  const HttpReply unauth = t.Post("/api/site", {"Content-Type: application/json"}, wipe);
  EXPECT_TRUE(unauth.Has(t.token_file)) << "the 401 names the token file: " << unauth.body;
  EXPECT_TRUE(unauth.Has("WWW-Authenticate: Bearer"));
  EXPECT_FALSE(unauth.Has(t.token)) << "the token never leaves the unit";
  // A dry run needs no token; the page's own origin with the token saves.
  EXPECT_EQ(t.Post("/api/site?dry_run=1", {"Content-Type: application/json"}, wipe).status, 200);
  EXPECT_EQ(Slurp(t.site), before);
  const HttpReply ok = t.Post(
      "/api/site",
      {"Content-Type: application/json; charset=utf-8", "Origin: http://" + t.Host(), auth}, wipe);
  EXPECT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(Slurp(t.site).find("cw1"), std::string::npos);
  // /metrics counts what was refused.
  const HttpReply m = t.Get("/metrics", t.Host());
  EXPECT_TRUE(m.Has("p2cws_http_rejected_total{reason=\"content_type\"} 4")) << m.body;
  EXPECT_TRUE(m.Has("p2cws_http_rejected_total{reason=\"origin\"} 4")) << m.body;
}

TEST(Dashboard, AuthCanBeTurnedOffExplicitly) {
  DashboardConfig c;
  c.auth_enabled = false;
  TestDashboard t("noauth", c);
  EXPECT_FALSE(fs::exists(t.token_file));
  EXPECT_EQ(t.Post("/api/site", {"Content-Type: application/json"}, R"({"lanes":null})").status,
            200);
  EXPECT_EQ(t.Post("/api/site", {"Content-Type: text/plain"}, R"({"lanes":null})").status, 415)
      << "the Content-Type and Origin checks stay";
}

TEST(Dashboard, DeepBodyIsRefusedAndTheServerLives) {
  TestDashboard t("deep");
  const std::string before = Slurp(t.site);
  const std::string deep = R"({"regions": )" + p2cws::testing::DeepArray(10000) + "}";
  for (const char* target : {"/api/site?dry_run=1", "/api/site"}) {
    const HttpReply r = t.Post(
        target, {"Content-Type: application/json", "Authorization: Bearer " + t.token}, deep);
    EXPECT_EQ(r.status, 400) << r.body;
    EXPECT_TRUE(r.Has("nested deeper than 64 levels")) << r.body;
  }
  // 64 deep in the body is the bound: accepted by the scan, then refused by the site's own
  // validation (not a site), never a crash.
  const std::string at = R"({"regions": )" + p2cws::testing::DeepArray(63) + "}";
  EXPECT_EQ(t.Post("/api/site?dry_run=1", {"Content-Type: application/json"}, at).status, 422);
  EXPECT_EQ(Slurp(t.site), before);
  EXPECT_EQ(t.Get("/healthz", t.Host()).status, 200);
}

TEST(Dashboard, SiteCheckHookRefusesAnotherCameraSize) {
  DashboardConfig c;
  std::atomic<int> calls{0};
  c.validate_site = [&](const site::Site& s) -> std::string {
    ++calls;
    return s.width_px == 768 && s.height_px == 576 ? "" : "not the camera's 768x576";
  };
  TestDashboard t("hook", c);
  const std::string before = Slurp(t.site);
  const std::vector<std::string> h = {"Content-Type: application/json",
                                      "Authorization: Bearer " + t.token};
  HttpReply r = t.Post("/api/site", h, R"({"image_size_px": [1920, 1080]})");
  EXPECT_EQ(r.status, 422);
  EXPECT_TRUE(r.Has("not the camera's 768x576")) << r.body;
  EXPECT_EQ(Slurp(t.site), before);
  r = t.Post("/api/site?dry_run=1", h, R"({"image_size_px": [1920, 1080]})");
  EXPECT_EQ(r.status, 422) << "a dry run is checked too";
  EXPECT_EQ(t.Post("/api/site", h, R"({"image_size_px": [768, 576]})").status, 200);
  EXPECT_EQ(calls.load(), 3);
}

TEST(Dashboard, SiteApiNamesTheFileNotItsFolder) {
  TestDashboard t("names");
  const HttpReply r = t.Get("/api/site", t.Host());
  ASSERT_EQ(r.status, 200);
  const json j = json::parse(r.body);
  EXPECT_EQ(j["file"], "site.yaml");
  EXPECT_FALSE(j.contains("path"));
  EXPECT_FALSE(r.Has(t.dir)) << r.body;
  EXPECT_EQ(j["auth_required"], true);
  // An invalid file on disk: its error names the file only.
  std::ofstream(t.site) << "name: x\nimage_size_px: [768]\n";
  const HttpReply bad = t.Get("/api/site", t.Host());
  EXPECT_FALSE(bad.Has(t.dir)) << bad.body;
  EXPECT_TRUE(bad.Has("site.yaml")) << bad.body;
}

TEST(Dashboard, PagesCannotBeFramedOrSniffed) {
  TestDashboard t("headers");
  const HttpReply r = t.Get("/editor", t.Host());
  EXPECT_TRUE(r.Has("frame-ancestors 'none'")) << r.head;
  EXPECT_TRUE(r.Has("X-Frame-Options: DENY")) << r.head;
  EXPECT_TRUE(r.Has("X-Content-Type-Options: nosniff")) << r.head;
  EXPECT_TRUE(r.Has("id=\"token\"")) << "the editor has a token field";
  EXPECT_FALSE(r.Has("Access-Control-Allow-Origin")) << "no CORS: other origins read nothing";
}

// Slowloris: `n` connections each sending one header line every 4 s. The gate holds them (no
// worker), /healthz and /metrics answer at once, and after header_timeout_s (5 s) the slow ones
// are closed with 408.
void SlowHeadsDoNotStarve(int n) {
  TestDashboard t("slow-" + std::to_string(n));
  std::vector<std::unique_ptr<SlowClient>> slow;
  for (int i = 0; i < n; ++i) {
    slow.push_back(std::make_unique<SlowClient>(t.port));
    ASSERT_TRUE(slow.back()->Connected());
  }
  double worst = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  bool ticked = false;
  while (elapsed() < 4.6) {
    for (const char* path : {"/healthz", "/metrics"}) {
      const HttpReply r = t.Get(path, t.Host());
      EXPECT_EQ(r.status, 200) << path << " at " << elapsed() << " s";
      worst = std::max(worst, r.seconds);
    }
    if (!ticked && elapsed() > 4.0) {  // one header line every 4 s
      for (auto& s : slow) s->Tick();
      ticked = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  EXPECT_LT(worst, 2.0) << "slowest /healthz or /metrics with " << n << " slow clients";
  EXPECT_LT(worst, 1.0) << "(the target: within ~1 s)";
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // past the 5 s head deadline
  int closed = 0;
  for (auto& s : slow) {
    const std::string got = s->ClosedWith();
    closed += !got.empty();
    if (!got.empty() && got != "(closed)") EXPECT_NE(got.find("408"), std::string::npos) << got;
  }
  EXPECT_EQ(closed, n) << "slow heads are cut at header_timeout_s";
  EXPECT_EQ(t.Get("/api/state", t.Host()).status, 200) << "normal requests still work";
  const HttpReply m = t.Get("/metrics", t.Host());
  EXPECT_TRUE(
      m.Has("p2cws_http_connections_total{outcome=\"header_timeout\"} " + std::to_string(n)))
      << m.body;
}

TEST(HttpFront, EightSlowClientsDoNotStarveHealthz) { SlowHeadsDoNotStarve(8); }
TEST(HttpFront, SixtyFourSlowClientsDoNotStarveHealthz) { SlowHeadsDoNotStarve(64); }

TEST(HttpFront, SlowBodiesAndOversizedHeadsHoldNoWorker) {
  DashboardConfig c;
  c.limits.threads = 2;  // so that two held workers would starve everything
  c.limits.header_timeout_s = 1;
  c.limits.request_timeout_s = 2;
  TestDashboard t("body", c);
  std::vector<int> fds;
  for (int i = 0; i < 4; ++i) {  // complete heads, bodies that never come
    const int fd = p2cws::testing::ConnectLoopback(t.port);
    const std::string head = "POST /api/site?dry_run=1 HTTP/1.1\r\nHost: " + t.Host() +
                             "\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{";
    ASSERT_EQ(send(fd, head.data(), head.size(), MSG_NOSIGNAL), static_cast<ssize_t>(head.size()));
    fds.push_back(fd);
  }
  const HttpReply h = t.Get("/healthz", t.Host());
  EXPECT_EQ(h.status, 200);
  EXPECT_LT(h.seconds, 1.0);
  const HttpReply big = RawHttp(t.port, "GET /healthz HTTP/1.1\r\nHost: " + t.Host() +
                                            "\r\nX-Big: " + std::string(20000, 'a') + "\r\n\r\n");
  EXPECT_EQ(big.status, 431);
  const HttpReply uri =
      RawHttp(t.port, HttpRequest("GET", "/" + std::string(12000, 'a'), t.Host()));
  EXPECT_EQ(uri.status, 414) << "httplib's URI limit (8192)";
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  for (int fd : fds) {
    const HttpReply r = p2cws::testing::ReadReply(fd, 0.5, std::chrono::steady_clock::now());
    EXPECT_EQ(r.status, 408) << "a body not complete within request_timeout_s";
    close(fd);
  }
}

TEST(HttpFront, PerClientCapClosesTheOldestWaitingConnection) {
  DashboardConfig c;
  c.limits.max_connections_per_client = 4;
  TestDashboard t("cap", c);
  std::vector<std::unique_ptr<SlowClient>> idle;
  idle.reserve(4);
  for (int i = 0; i < 4; ++i) idle.push_back(std::make_unique<SlowClient>(t.port));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(t.Get("/healthz", t.Host()).status, 200) << "a new request evicts an idle one";
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(idle[0]->ClosedWith(), "(closed)") << "the oldest waiting one";
  EXPECT_EQ(idle[3]->ClosedWith(), "");
  EXPECT_TRUE(t.Get("/metrics", t.Host()).Has("outcome=\"evicted\"} 1"));
}

TEST(HttpFront, TwoHundredParallelClientsAreAllAnswered) {
  TestDashboard t("parallel");
  std::atomic<int> ok{0};
  std::vector<std::thread> threads;
  threads.reserve(200);
  for (int i = 0; i < 200; ++i) {
    threads.emplace_back([&] { ok += t.Get("/healthz", t.Host()).status == 200; });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(ok.load(), 200);
}

}  // namespace
}  // namespace p2cws::service
