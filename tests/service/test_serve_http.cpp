// `p2cws serve` as a process, attacked through its dashboard (docs/SERVICE.md, "Who may call
// what" and "Slow clients"): a 10 000-level JSON body, a cross-origin no-cors POST, a forged
// Host on the raw frame, a site for another camera size, the site file's folder in /api/site,
// 8 and 64 slowloris connections; CAM counters on /metrics; the token file's start-up checks.
// Pipeline off (no models), the demo video as the camera.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "common/mqtt_test_util.h"
#include "common/run_cli.h"
#include "core/paths.h"
#include "http_test_util.h"
#include "v2x/udp.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
using p2cws::testing::HttpReply;
using p2cws::testing::HttpRequest;
using p2cws::testing::RawHttp;
using p2cws::testing::WaitFor;
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// One `p2cws serve` in its own folder (also its working directory): site.yaml (a copy of
// sites/vtest.yaml, 768x576 like the demo video), state/ for the token.
struct Serve {
  std::string dir;
  int port = p2cws::testing::FreeTcpPort();
  pid_t pid = -1;
  explicit Serve(const std::string& name) {
    dir = ::testing::TempDir() + "/serve-http-" + std::to_string(getpid()) + "-" + name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(std::string(P2CWS_SOURCE_DIR) + "/sites/vtest.yaml", dir + "/site.yaml");
  }
  ~Serve() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  std::string Config(const std::string& extra, const std::string& source) const {
    return "rsu_id: serve-http\nsource: " + source + "\nsite: " + dir +
           "/site.yaml\npipeline: {enabled: false}\nstate_dir: " + dir + "/state\n" + extra;
  }
  void Start(const std::string& extra = "http: {port: PORT}\n",
             const std::string& source = "{uri: demo, loop: true, realtime: true}") {
    std::string yaml = Config(extra, source);
    yaml.replace(yaml.find("PORT"), 4, std::to_string(port));
    std::ofstream(dir + "/svc.yaml") << yaml;
    pid = fork();
    if (pid == 0) {
      if (chdir(dir.c_str()) != 0) _exit(126);
      freopen("out.json", "w", stdout);
      freopen("err.log", "w", stderr);
      execl(std::getenv("P2CWS_BIN"), "p2cws", "serve", "--config", "svc.yaml", "--run-for", "90",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    ASSERT_TRUE(WaitFor([&] { return Get("/healthz").status > 0; }, 20)) << Slurp(dir + "/err.log");
  }
  bool Alive() const { return pid > 0 && waitpid(pid, nullptr, WNOHANG) == 0; }
  int Stop() {
    kill(pid, SIGTERM);
    int st = 0;
    waitpid(pid, &st, 0);
    pid = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
  }
  std::string Host() const { return "127.0.0.1:" + std::to_string(port); }
  std::string Token() const { return Slurp(dir + "/state/dashboard.token").substr(0, 64); }
  HttpReply Get(const std::string& path, const std::string& host = "") const {
    return RawHttp(port, HttpRequest("GET", path, host.empty() ? Host() : host));
  }
  HttpReply Post(const std::string& path, const std::vector<std::string>& headers,
                 const std::string& body) const {
    return RawHttp(port, HttpRequest("POST", path, Host(), headers, body), 10);
  }
};

bool HaveDemo() { return core::FileExists(core::DemoVideo()); }

TEST(ServeHttp, AttacksOnTheEditorChangeNothingAndKillNothing) {
  if (!HaveDemo()) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  Serve s("attacks");
  s.Start();
  const std::string site = s.dir + "/site.yaml";
  const std::string before = Slurp(site);
  // 1. A 20 KB body nested 10 000 deep: refused at the boundary, the service lives.
  const std::string deep = R"({"regions": )" + p2cws::testing::DeepArray(10000) + "}";
  HttpReply r = s.Post("/api/site?dry_run=1", {"Content-Type: application/json"}, deep);
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_TRUE(r.Has("nested deeper than 64 levels")) << r.body;
  EXPECT_TRUE(s.Alive()) << "the deep body killed the service";
  EXPECT_EQ(s.Get("/healthz").status > 0, true);
  // 2. A page on another origin: fetch(url, {mode: 'no-cors', Content-Type text/plain}).
  r = s.Post("/api/site", {"Content-Type: text/plain;charset=UTF-8", "Origin: http://evil.example"},
             R"({"crosswalks":null,"lanes":null})");
  EXPECT_EQ(r.status, 415) << r.body;
  r = s.Post("/api/site", {"Content-Type: application/json", "Origin: http://evil.example"},
             R"({"crosswalks":null,"lanes":null})");
  EXPECT_EQ(r.status, 403) << r.body;
  r = s.Post("/api/site", {"Content-Type: application/json"}, R"({"crosswalks":null})");
  EXPECT_EQ(r.status, 401) << r.body;
  EXPECT_EQ(Slurp(site), before) << "the site was changed without the token";
  // 3. DNS rebinding: the attacker's name in Host reaches nothing, the raw frame least of all.
  EXPECT_EQ(s.Get("/frame.jpg?raw=1", "evil.example:" + std::to_string(s.port)).status, 421);
  EXPECT_EQ(s.Get("/api/site", "evil.example").status, 421);
  // 4. /api/site names the file, not where it is.
  r = s.Get("/api/site");
  EXPECT_EQ(r.status, 200);
  EXPECT_FALSE(r.Has(s.dir)) << r.body;
  EXPECT_EQ(json::parse(r.body)["file"], "site.yaml");
  // 5. A site for a camera the unit does not have: refused (the next start would exit 2).
  const std::string auth = "Authorization: Bearer " + s.Token();
  r = s.Post("/api/site", {"Content-Type: application/json", auth},
             R"({"image_size_px": [1920, 1080]})");
  EXPECT_EQ(r.status, 422) << r.body;
  EXPECT_TRUE(r.Has("the camera delivers 768x576")) << r.body;
  EXPECT_EQ(Slurp(site), before);
  // 6. The page's own request with the token still saves.
  r = s.Post("/api/site", {"Content-Type: application/json", "Origin: http://" + s.Host(), auth},
             R"({"lanes": null})");
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(Slurp(site + ".bak"), before);
  EXPECT_FALSE(Slurp(s.dir + "/err.log").find(s.Token()) != std::string::npos)
      << "the token is never logged";
  EXPECT_EQ(s.Stop(), 0);
}

// The editor refuses saves while the camera's image size is not known (not opened yet).
TEST(ServeHttp, EditorRefusesSavesUntilTheCameraIsOpen) {
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  Serve s("no-camera");
  const int closed = p2cws::testing::FreeTcpPort();  // nobody listens: the camera is down
  s.Start("http: {port: PORT}\n", "{uri: 'rtsp://127.0.0.1:" + std::to_string(closed) +
                                      "/cam', reconnect_delay_s: 0.2, reconnect_max_delay_s: 0.5}");
  const HttpReply r = s.Post("/api/site?dry_run=1", {"Content-Type: application/json"},
                             R"({"image_size_px": [768, 576]})");
  EXPECT_EQ(r.status, 422) << r.body;
  EXPECT_TRUE(r.Has("camera is not open yet")) << r.body;
}

void SlowClientsAgainstServe(int n) {
  if (!HaveDemo()) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  Serve s("slow-" + std::to_string(n));
  s.Start();
  std::vector<std::unique_ptr<p2cws::testing::SlowClient>> slow;
  slow.reserve(n);
  for (int i = 0; i < n; ++i) slow.push_back(std::make_unique<p2cws::testing::SlowClient>(s.port));
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  double worst = 0;
  int probes = 0;
  bool ticked = false;
  while (elapsed() < 4.6) {
    for (const char* path : {"/healthz", "/metrics"}) {
      const HttpReply r = s.Get(path);
      EXPECT_GT(r.status, 0) << path << " unanswered at " << elapsed() << " s";
      worst = std::max(worst, r.seconds);
      ++probes;
    }
    if (!ticked && elapsed() > 4.0) {
      for (auto& c : slow) c->Tick();  // a header line every 4 s
      ticked = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  EXPECT_LT(worst, 2.0) << probes << " probes with " << n << " slow connections";
  EXPECT_EQ(s.Get("/api/state").status, 200) << "normal requests still work";
  EXPECT_EQ(s.Stop(), 0);
}

TEST(ServeHttp, EightSlowClientsDoNotStarveHealthzOrMetrics) { SlowClientsAgainstServe(8); }
TEST(ServeHttp, SixtyFourSlowClientsDoNotStarveHealthzOrMetrics) { SlowClientsAgainstServe(64); }

TEST(ServeHttp, CamCountersAreOnMetrics) {
  if (!HaveDemo()) GTEST_SKIP() << "demo video missing";
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  Serve s("cam");
  const int cam_port = p2cws::testing::FreeTcpPort();  // a free UDP port too, in practice
  s.Start("http: {port: PORT}\nv2x: {pcap: " + s.dir +
          "/x.pcap, cam_listen_port: " + std::to_string(cam_port) + "}\n");
  v2x::UdpSender tx("127.0.0.1", static_cast<uint16_t>(cam_port));
  const std::vector<uint8_t> garbage(40, 0xAB);
  // Until the CAM thread listens (start-up takes a moment) and counts the garbage.
  ASSERT_TRUE(WaitFor(
      [&] {
        tx.Send(garbage);
        const HttpReply m = s.Get("/metrics");
        return m.Has("p2cws_cam_total{outcome=\"rejected\"} ") &&
               !m.Has("p2cws_cam_total{outcome=\"rejected\"} 0\n");
      },
      10));
  const HttpReply m = s.Get("/metrics");
  EXPECT_TRUE(m.Has("p2cws_cam_rejected_total{reason=")) << m.body;
  EXPECT_TRUE(m.Has("p2cws_cam_reports_accepted_total 0")) << m.body;
  EXPECT_FALSE(m.Has("p2cws_cam_total{outcome=\"received\"} 0\n")) << m.body;
  EXPECT_EQ(s.Stop(), 0);
}

TEST(ServeHttp, TokenFileAndHttpConfigErrorsNameFileAndKey) {
  ASSERT_NE(std::getenv("P2CWS_BIN"), nullptr) << "run through ctest";
  const std::string dir = ::testing::TempDir() + "/serve-http-config-" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string token = dir + "/open.token";
  std::ofstream(token) << std::string(64, 'a') << "\n";
  chmod(token.c_str(), 0644);
  struct Case {
    std::string yaml, expect;
  };
  for (const Case& c : std::vector<Case>{
           {"http: {port: 0, auth: {token_file: " + token + "}}\n",
            "http.auth.token_file: " + token + ": readable or writable by group or others"},
           {"http: {auth: {enable: false}}\n", "http.auth.enable: unknown key"},
           {"http: {allowed_hosts: ['evil example']}\n", "http.allowed_hosts[0]: 'evil example'"},
           {"http: {header_timeout_s: 0}\n", "http.header_timeout_s: must be > 0"},
           {"http: {threads: 0}\n", "http.threads: must be in [1, 1024]"},
           {"state_dir: ''\n", "state_dir: must not be empty"},
       }) {
    const std::string cfg = dir + "/bad.yaml";
    std::ofstream(cfg) << "source: {uri: demo}\npipeline: {enabled: false}\n" << c.yaml;
    const auto r = p2cws::testing::RunP2cws("serve --config " + cfg + " --run-for 1", true);
    EXPECT_EQ(r.status, 2) << c.yaml << r.out;
    EXPECT_NE(r.out.find(cfg + ": " + c.expect), std::string::npos) << c.yaml << r.out;
  }
}

}  // namespace
}  // namespace p2cws::service
