#include "service/cam_input.h"

#include <cmath>

#include "core/system.h"
#include "service/metrics.h"
#include "v2x/cam_receiver.h"
#include "v2x/udp.h"

namespace p2cws::service {

CamInput::CamInput(const std::string& bind, int port, const core::GeoPosition& origin,
                   io::VehicleReportValidator* reports)
    : reports_(reports) {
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
    const auto res = receiver_->Receive(d->bytes.data(), d->bytes.size(), now_us);
    {
      std::lock_guard<std::mutex> lock(live_mu_);
      live_ = receiver_->stats();
    }
    if (!res.report) continue;
    const v2x::VehicleReport& v = *res.report;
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
    if (reports_->Submit(r, static_cast<double>(now_us) / 1e6).accepted) ++submitted_;
  }
}

nlohmann::json CamInput::Stats() const {
  // The receiver's counters are written on the thread: read after Stop().
  return {{"cam_received", receiver_->stats().received},
          {"cam_accepted", receiver_->stats().accepted},
          {"cam_rejected", receiver_->stats().rejected_total()},
          {"cam_reports_accepted", submitted_.load()}};
}

std::string CamInput::MetricsText() const {
  v2x::CamReceiverStats s;
  {
    std::lock_guard<std::mutex> lock(live_mu_);
    s = live_;
  }
  return CamMetricsText(s, submitted_.load());
}

}  // namespace p2cws::service
