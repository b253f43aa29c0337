#include "service/dashboard.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/error.h"
#include "core/log_throttle.h"
#include "core/system.h"
#include "service/dashboard_send.h"
#include "service/http_policy.h"
#include "service/http_router.h"
#include "service/site_edit.h"
#include "service/site_json.h"
#include "site/site.h"

namespace p2cws::service {
namespace {

using nlohmann::json;

using detail::SendJson;
using detail::SendPage;

std::string EncodeJpeg(const cv::Mat& img, int quality) {
  if (img.empty()) return {};
  std::vector<uchar> buf;
  cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return std::string(buf.begin(), buf.end());
}

json PointsJson(const std::vector<cv::Point2d>& pts) {
  json a = json::array();
  for (const auto& p : pts) a.push_back({p.x, p.y});
  return a;
}

const char* RejectName(Dashboard::Reject r) {
  switch (r) {
    case Dashboard::Reject::kHost:
      return "host";
    case Dashboard::Reject::kContentType:
      return "content_type";
    case Dashboard::Reject::kOrigin:
      return "origin";
    case Dashboard::Reject::kAuth:
      return "auth";
    case Dashboard::Reject::kTooDeep:
      return "too_deep";
    default:
      return "bad_json";
  }
}

core::LogThrottle& Throttle() {
  static core::LogThrottle t(3, 60);
  return t;
}

}  // namespace

std::string Dashboard::Refuse(Reject reason, const std::string& client, const std::string& why) {
  ++rejected_[static_cast<int>(reason)];
  if (auto n = Throttle().Allow(std::string("refuse-") + RejectName(reason)); n >= 0) {
    spdlog::warn("dashboard: refused a request from {}: {}{}", client, why, core::Suppressed(n));
  }
  return why;
}

std::string Dashboard::RejectMetricsText() const {
  std::string o =
      "# HELP p2cws_http_rejected_total Dashboard requests refused, by reason\n"
      "# TYPE p2cws_http_rejected_total counter\n";
  for (int i = 0; i < static_cast<int>(Reject::kCount); ++i) {
    o += std::string("p2cws_http_rejected_total{reason=\"") + RejectName(static_cast<Reject>(i)) +
         "\"} " + std::to_string(rejected_[i].load()) + "\n";
  }
  return o;
}

std::unique_ptr<Dashboard> Dashboard::Start(const DashboardConfig& config, HealthFn health,
                                            MetricsFn metrics) {
  const std::string where = (config.config_file.empty() ? "" : config.config_file + ": ") + "http";
  if (config.port < 0 || config.port > 65535) {
    throw core::Error(where + ".port: " + std::to_string(config.port) + " outside 0-65535");
  }
  if (!(config.jpeg_rate_hz > 0)) throw core::Error(where + ".jpeg_rate_hz: must be > 0");
  std::unique_ptr<Dashboard> d(new Dashboard());
  d->config_ = config;
  d->health_ = std::move(health);
  d->metrics_ = std::move(metrics);
  if (config.auth_enabled) {
    if (config.token_file.empty()) throw core::Error(where + ".auth.token_file: is required");
    bool created = false;
    try {
      d->token_ = LoadOrCreateToken(config.token_file, &created);
    } catch (const core::Error& e) {
      throw core::Error(where + ".auth.token_file: " + e.what());
    }
    spdlog::info("dashboard: saving the site needs the bearer token in {}{}", config.token_file,
                 created ? " (new)" : "");
  } else {
    spdlog::warn("dashboard: http.auth is disabled: anyone who can reach {} can change the site",
                 config.bind_address);
  }
  d->router_ = std::make_unique<HttpRouter>();
  httplib::Server& srv = *d->router_;
  srv.set_payload_max_length(config.max_body_bytes);
  srv.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                           {"X-Frame-Options", "DENY"},
                           {"Referrer-Policy", "no-referrer"}});
  d->AddPageRoutes();
  d->AddApiRoutes();
  d->AddSiteRoutes();
  d->AddHistoryRoutes();
  srv.set_exception_handler(
      [](const httplib::Request& req, httplib::Response& res, const std::exception_ptr& ep) {
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {  // logged, not shown: it may name local paths
          spdlog::warn("dashboard: {} {} failed: {}", req.method, req.path, e.what());
        } catch (...) {
        }
        SendJson(res, {{"error", "internal error"}}, 500);
      });
  d->allowed_hosts_ = AllowedHosts(config.bind_address, config.allowed_hosts);
  d->port_ = config.port;  // port 0: known once bound, before anyone can know it
  d->front_ = HttpFront::Start(config.bind_address, config.port, config.limits, d->router_.get());
  d->port_ = d->front_->Port();
  spdlog::info("dashboard: http://{}:{}/", config.bind_address, d->port_);
  return d;
}

void Dashboard::AddPageRoutes() {
  Dashboard* self = this;
  httplib::Server& srv = *router_;
  // Every request, every route: the Host must name this unit (DNS rebinding sends another).
  srv.set_pre_routing_handler([self](const httplib::Request& req, httplib::Response& res) {
    if (req.get_header_value_count("Host") != 1) {  // RFC 9112 §3.2
      self->Refuse(Reject::kHost, req.remote_addr, "no Host header, or several");
      SendJson(res, {{"error", "exactly one Host header is required"}}, 400);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (!HostAllowed(req.get_header_value("Host"), self->allowed_hosts_, self->port_)) {
      self->Refuse(Reject::kHost, req.remote_addr, "Host not served here");
      SendJson(res, {{"error", "misdirected request: this Host is not served here"}}, 421);
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  srv.Get("/", [](const httplib::Request&, httplib::Response& res) {
    SendPage(res, DashboardPageHtml());
  });
  srv.Get("/editor",
          [](const httplib::Request&, httplib::Response& res) { SendPage(res, EditorPageHtml()); });
  srv.Get("/frame.jpg", [self](const httplib::Request& req, httplib::Response& res) {
    std::string body;
    {
      std::lock_guard<std::mutex> lock(self->mu_);
      body = req.has_param("raw") ? self->jpeg_raw_ : self->jpeg_annotated_;
    }
    if (body.empty()) {
      SendJson(res, {{"error", "no frame yet"}}, 503);
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_content(body, "image/jpeg");
  });
  srv.Get("/stream.mjpg", [self](const httplib::Request&, httplib::Response& res) {
    if (self->mjpeg_clients_.fetch_add(1) >= self->config_.max_mjpeg_clients) {
      --self->mjpeg_clients_;
      SendJson(res, {{"error", "too many stream clients; use /frame.jpg"}}, 503);
      return;
    }
    res.set_chunked_content_provider(
        "multipart/x-mixed-replace; boundary=frame",
        [self, last = int64_t{-1}](size_t, httplib::DataSink& sink) mutable {
          while (!self->stopping_) {
            std::string jpg;
            int64_t stamp;
            {
              std::lock_guard<std::mutex> lock(self->mu_);
              jpg = self->jpeg_annotated_;
              stamp = self->jpeg_steady_us_;
            }
            if (!jpg.empty() && stamp != last) {
              last = stamp;
              const std::string head = "--frame\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                                       std::to_string(jpg.size()) + "\r\n\r\n";
              if (!sink.write(head.data(), head.size()) || !sink.write(jpg.data(), jpg.size()) ||
                  !sink.write("\r\n", 2)) {
                return false;
              }
              return true;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          }
          sink.done();
          return true;
        },
        [self](bool) { --self->mjpeg_clients_; });
  });
}

void Dashboard::AddApiRoutes() {
  Dashboard* self = this;
  httplib::Server& srv = *router_;
  srv.Get("/api/state", [self](const httplib::Request&, httplib::Response& res) {
    SendJson(res, self->StateJson());
  });
  // The bird's-eye map's fixed part: the site's geometry in metres (SiteMapJson).
  srv.Get("/api/map", [self](const httplib::Request&, httplib::Response& res) {
    SendJson(res,
             self->config_.map.is_null() ? json{{"error", "no site with a ground plane"}}
                                         : self->config_.map,
             self->config_.map.is_null() ? 404 : 200);
  });
  srv.Get("/healthz", [self](const httplib::Request&, httplib::Response& res) {
    const json h = self->health_ ? self->health_() : json{{"healthy", true}};
    const bool ok = h.value("healthy", false);
    SendJson(res,
             {{"status", ok ? "ok" : "degraded"}, {"reasons", h.value("reasons", json::array())}},
             ok ? 200 : 503);
  });
  srv.Get("/metrics", [self](const httplib::Request&, httplib::Response& res) {
    std::string text = self->metrics_ ? self->metrics_() : std::string();
    text += self->RejectMetricsText();
    if (self->front_) text += self->front_->MetricsText();
    res.set_content(text, "text/plain; version=0.0.4; charset=utf-8");
  });
}

void Dashboard::AddSiteRoutes() {
  Dashboard* self = this;
  httplib::Server& srv = *router_;
  srv.Get("/api/site", [self](const httplib::Request&, httplib::Response& res) {
    if (self->config_.site_path.empty()) {
      SendJson(res, {{"error", "no site file configured"}}, 404);
      return;
    }
    try {
      json j = ReadSiteJson(self->config_.site_path);  // the file's name, never its directory
      j["writable"] = true;
      j["auth_required"] = self->config_.auth_enabled;
      SendJson(res, j);
    } catch (const core::Error& e) {
      SendJson(res, {{"error", e.what()}}, 500);
    }
  });
  srv.Post("/api/site", [self](const httplib::Request& req, httplib::Response& res) {
    self->HandleSitePost(req, res);
  });
}

// POST /api/site: the checks of a state-changing request (docs/SERVICE.md "Who may call
// what"), in this order, then the save.
void Dashboard::HandleSitePost(const httplib::Request& req, httplib::Response& res) {
  const bool dry_run = req.has_param("dry_run");
  auto refuse = [&](Reject reason, int status, const std::string& why) {
    SendJson(res, {{"ok", false}, {"error", Refuse(reason, req.remote_addr, why)}}, status);
  };
  // A cross-origin page can send text/plain, form or multipart bodies without a CORS
  // preflight, never application/json (Fetch standard, "CORS-safelisted request-header").
  if (!IsJsonContentType(req.get_header_value("Content-Type"))) {
    return refuse(Reject::kContentType, 415, "Content-Type must be application/json");
  }
  if (req.has_header("Origin") &&
      !OriginAllowed(req.get_header_value("Origin"), allowed_hosts_, port_)) {
    return refuse(Reject::kOrigin, 403, "cross-origin request refused (Origin not allowed)");
  }
  if (req.get_header_value("Sec-Fetch-Site") == "cross-site") {
    return refuse(Reject::kOrigin, 403, "cross-site request refused (Sec-Fetch-Site)");
  }
  if (!dry_run && config_.auth_enabled &&
      !TokensEqual(BearerToken(req.get_header_value("Authorization")), token_)) {
    res.set_header("WWW-Authenticate", "Bearer realm=\"p2cws dashboard\"");  // RFC 6750 §3
    return refuse(Reject::kAuth, 401,
                  "saving needs the header 'Authorization: Bearer <token>'; the token is in " +
                      config_.token_file + " on the unit");
  }
  if (config_.site_path.empty()) {
    SendJson(res, {{"ok", false}, {"error", "no site file configured"}}, 404);
    return;
  }
  // Nesting is bounded before anything parses or converts the body (a 10 000-deep array).
  if (JsonNestingDepth(req.body) > kMaxSiteJsonDepth) {
    return refuse(Reject::kTooDeep, 400,
                  "JSON nested deeper than " + std::to_string(kMaxSiteJsonDepth) + " levels");
  }
  const json body = json::parse(req.body, nullptr, false);
  if (body.is_discarded() || !body.is_object()) {
    return refuse(Reject::kBadJson, 400, "request body is not a JSON object");
  }
  const json site = body.contains("site") ? body["site"] : body;
  std::lock_guard<std::mutex> lock(site_mu_);
  const SiteSaveResult r = SaveSiteJson(config_.site_path, site, dry_run, config_.validate_site);
  if (r.ok && !dry_run) spdlog::info("dashboard: site saved to {}", config_.site_path);
  if (!r.ok) {
    if (auto n = Throttle().Allow("site-refused"); n >= 0) {
      spdlog::info("dashboard: site edit refused: {}{}", r.error, core::Suppressed(n));
    }
  }
  SendJson(res, r.ToJson(), r.ok ? 200 : 422);
}

json SiteMapJson(const site::Site& s) {
  if (!s.HasGround() && !s.MultiCamera()) return nullptr;
  json cws = json::array(), roads = json::array(), lanes = json::array(), cams = json::array();
  for (const auto& c : s.crosswalks) {
    json entrances = json::array();
    for (const auto& e : c.entrances_m) entrances.push_back(PointsJson({e.p1_m, e.p2_m}));
    cws.push_back(
        {{"id", c.id}, {"polygon_m", PointsJson(c.polygon_m)}, {"entrances_m", entrances}});
  }
  for (const auto& r : s.roads)
    roads.push_back({{"id", r.id}, {"polygon_m", PointsJson(r.polygon_m)}});
  for (const auto& l : s.lanes) {
    lanes.push_back({{"id", l.id},
                     {"centerline_m", PointsJson(l.centerline_m)},
                     {"width_m", l.width_m},
                     {"next", l.next},
                     {"signal_group", l.signal_group ? json(*l.signal_group) : json(nullptr)}});
  }
  for (const auto& c : s.cameras)
    cams.push_back({{"id", c.id}, {"footprint_m", PointsJson(c.footprint_m)}});
  return {
      {"name", s.name}, {"crosswalks", cws}, {"roads", roads}, {"lanes", lanes}, {"cameras", cams}};
}

Dashboard::~Dashboard() { Stop(); }

void Dashboard::Stop() {
  stopping_ = true;
  if (front_) front_->Stop();
}

void Dashboard::UpdateFrame(const cv::Mat& raw_bgr, const cv::Mat& annotated_bgr,
                            std::vector<PedestrianObject> pedestrians,
                            std::vector<VehicleObject> vehicles, int64_t frame_index) {
  const int64_t now = core::SteadyMicros();
  bool encode;
  {
    std::lock_guard<std::mutex> lock(mu_);
    pedestrians_ = std::move(pedestrians);
    vehicles_ = std::move(vehicles);
    frame_index_ = frame_index;
    encode = now - jpeg_steady_us_ >= static_cast<int64_t>(1e6 / config_.jpeg_rate_hz);
    if (encode) jpeg_steady_us_ = now;
  }
  if (!encode) return;
  std::string ann =
      EncodeJpeg(annotated_bgr.empty() ? raw_bgr : annotated_bgr, config_.jpeg_quality);
  std::string raw = EncodeJpeg(raw_bgr, config_.jpeg_quality);
  std::lock_guard<std::mutex> lock(mu_);
  jpeg_annotated_ = std::move(ann);
  jpeg_raw_ = std::move(raw);
}

void Dashboard::OnWarning(const WarningMessage& w) {
  const int64_t now_ms = core::UnixMillis();
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = warnings_.begin(); it != warnings_.end();) {  // bounded: expired ones go
    if (it->second.expires_unix_ms > 0 && it->second.expires_unix_ms < now_ms) {
      it = warnings_.erase(it);
    } else {
      ++it;
    }
  }
  if (w.kind == WarningKind::kCancel) {
    warnings_.erase(w.conflict_id);
  } else {
    warnings_[w.conflict_id] = w;
  }
}

json Dashboard::ActiveWarnings() const {
  const int64_t now_ms = core::UnixMillis();
  json a = json::array();
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [id, w] : warnings_) {
    if (w.expires_unix_ms > 0 && w.expires_unix_ms < now_ms) continue;  // stale: not shown
    a.push_back(ToJson(w));
  }
  return a;
}

json Dashboard::StateJson() const {
  json peds = json::array(), vehs = json::array();
  int64_t index;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& p : pedestrians_) peds.push_back(ToJson(p));
    for (const auto& v : vehicles_) vehs.push_back(ToJson(v));
    index = frame_index_;
  }
  return {{"frame_index", index},
          {"unix_ms", core::UnixMillis()},
          {"health", health_ ? health_() : json::object()},
          {"pedestrians", peds},
          {"vehicles", vehs},
          {"warnings", ActiveWarnings()},
          {"site_editable", !config_.site_path.empty()}};
}

}  // namespace p2cws::service
