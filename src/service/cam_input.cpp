#include "service/cam_input.h"

#include <cmath>

#include "core/system.h"
#include "service/metrics.h"
#include "v2x/cam.h"
#include "v2x/cam_receiver.h"
#include "v2x/security/secured.h"
#include "v2x/udp.h"

namespace p2cws::service {

io::VehicleReport VehicleReportFromCam(const v2x::VehicleReport& v) {
  io::VehicleReport r;
  r.id = "its-" + std::to_string(v.station_id);
  r.t_s = static_cast<double>(v.t_us) / 1e6;
  r.position_m = v.position_m;
  r.speed_mps = std::isfinite(v.speed_mps) ? v.speed_mps : 0.0;
  r.heading_compass_deg = std::isfinite(v.heading_compass_deg) ? v.heading_compass_deg : 0.0;
  r.velocity_mps = core::DirectionFromHeadingDeg(r.heading_compass_deg) * r.speed_mps;
  if (std::isfinite(v.length_m) && std::isfinite(v.width_m) && v.length_m > 0 && v.width_m > 0) {
    r.length_m = v.length_m;
    r.width_m = v.width_m;
    r.has_size = true;
  }
  if (v.exterior_lights) r.indicator = v2x::IndicatorFromExteriorLights(*v.exterior_lights);
  return r;
}

CamInput::CamInput(const std::string& bind, int port, const core::GeoPosition& origin,
                   io::VehicleReportValidator* reports,
                   std::unique_ptr<v2x::sec::SecuredReceiver> security,
                   std::function<void()> on_new_station)
    : reports_(reports),
      security_(std::move(security)),
      on_new_station_(std::move(on_new_station)) {
  if (security_) security_live_ = std::make_unique<v2x::sec::SecurityStats>();
  socket_ = std::make_unique<v2x::UdpReceiver>(bind, port);
  receiver_ = std::make_unique<v2x::CamReceiver>(v2x::CamReceiverConfig{}, origin);
  thread_ = std::thread([this] { Loop(); });
}

CamInput::~CamInput() { Stop(); }

void CamInput::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void CamInput::Loop() {
  while (!stop_.load()) {
    const auto d = socket_->Receive(100);
    if (!d) continue;
    const int64_t now_us = core::UnixMicros();
    const uint8_t* bytes = d->bytes.data();
    size_t size = d->bytes.size();
    v2x::sec::SecuredReceiver::Result verified;
    if (security_) {
      verified = security_->Receive(bytes, size, now_us);
      {
        std::lock_guard<std::mutex> lock(live_mu_);
        *security_live_ = security_->stats();
      }
      if (verified.reject != v2x::sec::SecurityReject::kNone) continue;
      bytes = verified.packet.data();
      size = verified.packet.size();
    }
    const auto res = receiver_->Receive(bytes, size, now_us);
    {
      std::lock_guard<std::mutex> lock(live_mu_);
      live_ = receiver_->stats();
    }
    if (!res.report) continue;
    const v2x::VehicleReport& v = *res.report;
    if (now_us - known_pruned_us_ > 1000000) {  // forget stations the receiver expired
      known_stations_.clear();
      for (const v2x::VehicleReport& a : receiver_->Active()) known_stations_.insert(a.station_id);
      known_pruned_us_ = now_us;
    }
    if (known_stations_.insert(v.station_id).second && on_new_station_) on_new_station_();
    const io::VehicleReport r = VehicleReportFromCam(v);
    if (reports_->Submit(r, static_cast<double>(now_us) / 1e6).accepted) ++submitted_;
  }
}

nlohmann::json CamInput::Stats() const {
  // The receiver's counters are written on the thread: read after Stop().
  nlohmann::json j = {{"cam_received", receiver_->stats().received},
                      {"cam_accepted", receiver_->stats().accepted},
                      {"cam_rejected", receiver_->stats().rejected_total()},
                      {"cam_reports_accepted", submitted_.load()}};
  if (security_) {
    const v2x::sec::SecurityStats& s = security_->stats();
    int64_t rejected = 0;
    for (int64_t n : s.rejected) rejected += n;
    j["cam_signature_verified"] = s.verified;
    j["cam_security_rejected"] = rejected;
    j["cam_certificates_learnt"] = s.certificates_learnt;
  }
  return j;
}

std::string CamInput::MetricsText() const {
  v2x::CamReceiverStats s;
  v2x::sec::SecurityStats sec;
  {
    std::lock_guard<std::mutex> lock(live_mu_);
    s = live_;
    if (security_live_) sec = *security_live_;
  }
  std::string text = CamMetricsText(s, submitted_.load());
  if (security_) text += SecurityMetricsText(sec);
  return text;
}

}  // namespace p2cws::service
