#include "service/dashboard.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/system.h"
#include "service/site_edit.h"

namespace p2cws::service {
namespace {

using nlohmann::json;

void SendJson(httplib::Response& res, const json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
  res.set_header("Cache-Control", "no-store");
}

std::string EncodeJpeg(const cv::Mat& img, int quality) {
  if (img.empty()) return {};
  std::vector<uchar> buf;
  cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return std::string(buf.begin(), buf.end());
}

json PedestrianJson(const PedestrianObject& p) {
  return {
      {"id", p.id},
      {"box_px", {p.box_px.x, p.box_px.y, p.box_px.w, p.box_px.h}},
      {"position_m", std::isfinite(p.position_m.x) ? json::array({p.position_m.x, p.position_m.y})
                                                   : json(nullptr)},
      {"p_crossing", NumberOrNull(p.p_crossing)},
      {"speed_mps", NumberOrNull(p.speed_mps)},
      {"crosswalk_id", p.crosswalk_id.empty() ? json(nullptr) : json(p.crosswalk_id)}};
}

}  // namespace

std::unique_ptr<Dashboard> Dashboard::Start(const DashboardConfig& config, HealthFn health,
                                            MetricsFn metrics) {
  if (config.port < 0 || config.port > 65535) {
    throw core::Error("http: 'port' " + std::to_string(config.port) + " outside 0-65535");
  }
  if (!(config.jpeg_rate_hz > 0)) throw core::Error("http: 'jpeg_rate_hz' must be > 0");
  std::unique_ptr<Dashboard> d(new Dashboard());
  d->config_ = config;
  d->health_ = std::move(health);
  d->metrics_ = std::move(metrics);
  d->server_ = std::make_unique<httplib::Server>();
  httplib::Server& srv = *d->server_;
  Dashboard* self = d.get();
  srv.set_payload_max_length(config.max_body_bytes);
  srv.set_read_timeout(5, 0);
  srv.set_write_timeout(5, 0);

  srv.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(DashboardPageHtml(), "text/html; charset=utf-8");
  });
  srv.Get("/editor", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(EditorPageHtml(), "text/html; charset=utf-8");
  });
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
  srv.Get("/api/state", [self](const httplib::Request&, httplib::Response& res) {
    SendJson(res, self->StateJson());
  });
  srv.Get("/healthz", [self](const httplib::Request&, httplib::Response& res) {
    const json h = self->health_ ? self->health_() : json{{"healthy", true}};
    const bool ok = h.value("healthy", false);
    SendJson(res,
             {{"status", ok ? "ok" : "degraded"}, {"reasons", h.value("reasons", json::array())}},
             ok ? 200 : 503);
  });
  srv.Get("/metrics", [self](const httplib::Request&, httplib::Response& res) {
    res.set_content(self->metrics_ ? self->metrics_() : std::string(),
                    "text/plain; version=0.0.4; charset=utf-8");
  });
  srv.Get("/api/site", [self](const httplib::Request&, httplib::Response& res) {
    if (self->config_.site_path.empty()) {
      SendJson(res, {{"error", "no site file configured"}}, 404);
      return;
    }
    try {
      json j = ReadSiteJson(self->config_.site_path);
      j["writable"] = true;
      SendJson(res, j);
    } catch (const core::Error& e) {
      SendJson(res, {{"error", e.what()}}, 500);
    }
  });
  srv.Post("/api/site", [self](const httplib::Request& req, httplib::Response& res) {
    if (self->config_.site_path.empty()) {
      SendJson(res, {{"ok", false}, {"error", "no site file configured"}}, 404);
      return;
    }
    const json body = json::parse(req.body, nullptr, false);
    if (body.is_discarded() || !body.is_object()) {
      SendJson(res, {{"ok", false}, {"error", "request body is not a JSON object"}}, 400);
      return;
    }
    const json site = body.contains("site") ? body["site"] : body;
    std::lock_guard<std::mutex> lock(self->site_mu_);
    const SiteSaveResult r = SaveSiteJson(self->config_.site_path, site, req.has_param("dry_run"));
    if (r.ok && !req.has_param("dry_run")) {
      spdlog::info("dashboard: site saved to {}", self->config_.site_path);
    }
    SendJson(res, r.ToJson(), r.ok ? 200 : 422);
  });
  srv.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, const std::exception_ptr& ep) {
        std::string what = "internal error";
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        SendJson(res, {{"error", what}}, 500);
      });

  if (config.port == 0) {
    d->port_ = srv.bind_to_any_port(config.bind_address.c_str());
  } else {
    d->port_ = srv.bind_to_port(config.bind_address.c_str(), config.port) ? config.port : -1;
  }
  if (d->port_ <= 0) {
    throw core::Error("http: cannot listen on " + config.bind_address + ":" +
                      std::to_string(config.port) + " (in use, or not an address of this host)");
  }
  d->thread_ = std::thread([self] { self->server_->listen_after_bind(); });
  spdlog::info("dashboard: http://{}:{}/", config.bind_address, d->port_);
  return d;
}

Dashboard::~Dashboard() { Stop(); }

void Dashboard::Stop() {
  stopping_ = true;
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

void Dashboard::UpdateFrame(const cv::Mat& raw_bgr, const cv::Mat& annotated_bgr,
                            std::vector<PedestrianObject> pedestrians, int64_t frame_index) {
  const int64_t now = core::SteadyMicros();
  bool encode;
  {
    std::lock_guard<std::mutex> lock(mu_);
    pedestrians_ = std::move(pedestrians);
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
  json peds = json::array();
  int64_t index;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& p : pedestrians_) peds.push_back(PedestrianJson(p));
    index = frame_index_;
  }
  return {{"frame_index", index},
          {"unix_ms", core::UnixMillis()},
          {"health", health_ ? health_() : json::object()},
          {"pedestrians", peds},
          {"warnings", ActiveWarnings()},
          {"site_editable", !config_.site_path.empty()}};
}

}  // namespace p2cws::service
