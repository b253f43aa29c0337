// Dashboard — the RSU's local HTTP server, bound to 127.0.0.1 unless configured otherwise:
// cpp-httplib's request handling behind the front of service/http_front.h (slow clients cannot
// hold its threads). docs/SERVICE.md documents every route and who may call it.
//
//   GET  /              live page: annotated view (periodic JPEG), pedestrians with P(crossing),
//                       active warnings, health
//   GET  /editor        site editor on a camera frame (crosswalk entrances, polygons, ground-plane
//                       point pairs, reprojection error, save)
//   GET  /frame.jpg     newest annotated frame (?raw=1: the camera image without drawings)
//   GET  /stream.mjpg   the annotated view as MJPEG (multipart/x-mixed-replace)
//   GET  /api/state     JSON: health, pedestrians, active warnings
//   GET  /api/site      JSON: the site keys of the site file, its reprojection error
//   POST /api/site      JSON site keys -> validated with site::LoadSite and validate_site, saved
//                       (?dry_run=1: check); needs Content-Type application/json, an allowed
//                       Origin when one is sent, and (unless dry_run) the bearer token
//   GET  /metrics       Prometheus text format
//   GET  /healthz       200 {"status":"ok"} or 503 {"status":"degraded","reasons":[...]}
//   GET  /history       conflict history page: filters (time, level, crosswalk), the conflicts,
//                       a row's full record and its clip in a <video>
//   GET  /api/conflicts JSON {"conflicts": [...newest first], "total": n} from the conflict store
//                       (read-only); ?from=ISO&to=ISO&min_level=LEVEL&crosswalk=ID&limit=N
//                       (from included, to excluded, limit 200 by default, at most 1000); a bad
//                       or unknown parameter: 400 naming it; no store: 503
//   GET  /clips/NAME    a clip from <folder of the store>/clips/ (NAME: [A-Za-z0-9_-]{1,128}
//                       .mp4 or .webm, a regular file, no symlink; else 404), with byte ranges
//                       (206 + Content-Range; unsatisfiable or several ranges: 416)
//   GET  /report        the report (report::WriteReport) of the store, regenerated into
//                       <state_dir>/report/ at most once per report_min_interval_s
//   GET  /report/NAME   its figures (NAME: [A-Za-z0-9_-]{1,128}.svg or .png; else 404)
//
// Every request: a Host that is not in the allow-list (service/http_policy.h) gets 421.
//
// Contract
//   Inputs : DashboardConfig; Update*/OnWarning from the publisher thread (thread-safe); a health
//            callback (JSON with "healthy" and "reasons") and a metrics callback (text).
//   Errors : Start() throws core::Error when the address cannot be bound or the token file is
//            unusable ("FILE: http.auth.token_file: ..."). Request handlers never throw out: a
//            bad request gets a 4xx with a JSON error, counted (/metrics) and logged throttled.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "service/http_front.h"
#include "service/messages.h"

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace p2cws::site {
struct Site;
}

namespace p2cws::service {

class HttpRouter;

// The bird's-eye map's fixed part (GET /api/map): the site's crosswalks (polygon, kerb
// entrances), roads, lanes (centre-line, width, successors, signal group) and, for a
// multi-camera site, each camera's ground footprint, all in site metres; null without metres (a
// single-camera site without a ground plane).
nlohmann::json SiteMapJson(const site::Site& site);

struct DashboardConfig {
  std::string bind_address = "127.0.0.1";  // loopback unless an operator opens it up
  int port = 8080;                         // 0: any free port (tests); see Port()
  double jpeg_rate_hz = 5;                 // annotated frames encoded at most this often
  int jpeg_quality = 75;
  std::string site_path;  // the site file the editor edits ("" : read-only)
  // GET /api/map: the site in metres for the bird's-eye map (SiteMapJson); null: no map.
  nlohmann::json map;
  size_t max_body_bytes = 1 << 20;
  int max_mjpeg_clients = 2;  // each holds a server thread
  // Host names besides the bind address, localhost, 127.0.0.1 and [::1] ("name" or
  // "name:port"; docs/SERVICE.md "Who may call what").
  std::vector<std::string> allowed_hosts;
  bool auth_enabled = true;  // POST /api/site needs "Authorization: Bearer <token>"
  std::string token_file;    // the token (created when absent; required with auth)
  std::string config_file;   // the service config, to name it in errors ("" : none)
  HttpLimits limits;         // the slow-client defence (service/http_front.h)
  // A check of an edited site, once valid, against the running unit (e.g. the camera's image
  // size): "" to accept it, else the reason it is refused. Empty: no check.
  std::function<std::string(const site::Site&)> validate_site;
  // The conflict store (docs/ANALYTICS.md) that /history, /api/conflicts, /clips/ and /report
  // read; "" : none (those routes answer 503, /clips/ 404).
  std::string analytics_db;
  std::string state_dir;                 // /report writes into <state_dir>/report/
  double report_min_interval_s = 60;     // /report regenerates at most this often
  size_t max_conflicts_limit = 1000;     // /api/conflicts' `limit` at most
  size_t default_conflicts_limit = 200;  // ... and without one
};

class Dashboard {
 public:
  using HealthFn = std::function<nlohmann::json()>;  // {"healthy": bool, "reasons": [...], ...}
  using MetricsFn = std::function<std::string()>;    // Prometheus exposition text
  static std::unique_ptr<Dashboard> Start(const DashboardConfig& config, HealthFn health,
                                          MetricsFn metrics);
  ~Dashboard();
  void Stop();

  // The newest frame: the camera image and its annotated rendering (encoded here at most
  // jpeg_rate_hz), with the frame's pedestrians.
  void UpdateFrame(const cv::Mat& raw_bgr, const cv::Mat& annotated_bgr,
                   std::vector<PedestrianObject> pedestrians, std::vector<VehicleObject> vehicles,
                   int64_t frame_index);
  // Keeps the active warnings (cancel or expiry removes one).
  void OnWarning(const WarningMessage& w);
  nlohmann::json ActiveWarnings() const;

  int Port() const { return port_.load(); }

  // Why a request was refused, counted in p2cws_http_rejected_total{reason}.
  enum class Reject { kHost, kContentType, kOrigin, kAuth, kTooDeep, kBadJson, kCount };

 private:
  Dashboard() = default;
  nlohmann::json StateJson() const;
  void AddPageRoutes();
  void AddApiRoutes();
  void AddSiteRoutes();
  void AddHistoryRoutes();  // dashboard_history.cpp
  void HandleConflicts(const httplib::Request& req, httplib::Response& res) const;
  void HandleReport(httplib::Response& res);
  void HandleSitePost(const httplib::Request& req, httplib::Response& res);
  // Counts and logs (throttled) a refused request; returns `why`.
  std::string Refuse(Reject reason, const std::string& client, const std::string& why);
  std::string RejectMetricsText() const;

  DashboardConfig config_;
  HealthFn health_;
  MetricsFn metrics_;
  std::unique_ptr<HttpRouter> router_;
  std::unique_ptr<HttpFront> front_;
  std::atomic<int> port_{0};
  std::vector<std::string> allowed_hosts_;
  std::string token_;  // never logged
  std::atomic<int64_t> rejected_[static_cast<int>(Reject::kCount)] = {};

  mutable std::mutex mu_;
  std::string jpeg_annotated_, jpeg_raw_;
  int64_t jpeg_steady_us_ = 0;
  int64_t frame_index_ = -1;
  std::vector<PedestrianObject> pedestrians_;
  std::vector<VehicleObject> vehicles_;
  std::map<std::string, WarningMessage> warnings_;  // conflict id -> newest
  std::mutex site_mu_;                              // one save at a time
  std::atomic<int> mjpeg_clients_{0};
  std::atomic<bool> stopping_{false};
  std::mutex report_mu_;           // one report written at a time
  int64_t report_steady_us_ = -1;  // when the report was last written (-1: never)
};

// The HTML/JS of the pages (dashboard_pages.cpp).
const char* DashboardPageHtml();
const char* EditorPageHtml();
const char* HistoryPageHtml();

// A clip's file name as /clips/ serves it: [A-Za-z0-9_-]{1,128} then .mp4 or .webm.
bool IsClipName(const std::string& name);
// A report figure's file name as /report/ serves it: [A-Za-z0-9_-]{1,128} then .svg or .png.
bool IsFigureName(const std::string& name);

}  // namespace p2cws::service
