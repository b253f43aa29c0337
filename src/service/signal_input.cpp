#include "service/signal_input.h"

#include <cmath>
#include <sstream>

#include "core/system.h"
#include "service/metrics.h"
#include "v2x/udp.h"

namespace p2cws::service {

SignalInput::SignalInput(const std::string& bind, int mapem_port, int spatem_port,
                         std::unique_ptr<v2x::sec::SecuredReceiver> security,
                         SignalInputConfig config)
    : config_(config), security_(std::move(security)) {
  if (mapem_port > 0) {
    sockets_.push_back(std::make_unique<v2x::UdpReceiver>(bind, static_cast<uint16_t>(mapem_port)));
  }
  if (spatem_port > 0 && spatem_port != mapem_port) {
    sockets_.push_back(
        std::make_unique<v2x::UdpReceiver>(bind, static_cast<uint16_t>(spatem_port)));
  }
  thread_ = std::thread([this] { Loop(); });
}

SignalInput::~SignalInput() { Stop(); }

void SignalInput::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void SignalInput::Loop() {
  while (!stop_.load()) {
    if (sockets_.empty()) return;
    for (auto& s : sockets_) {
      // Two sockets: each waits 20 ms in turn. A datagram the kernel truncated is longer than
      // the receiver's cap and counted as oversized.
      const auto d = s->Receive(sockets_.size() == 1 ? 100 : 20);
      if (!d) continue;
      const int64_t now_us = core::UnixMicros();
      std::lock_guard<std::mutex> lock(mu_);
      const uint8_t* bytes = d->bytes.data();
      size_t size = d->bytes.size();
      v2x::sec::SecuredReceiver::Result verified;
      if (security_) {  // signature, chain, validity, region, ITS-AID before the decoder
        verified = security_->Receive(bytes, size, now_us);
        if (verified.reject != v2x::sec::SecurityReject::kNone) continue;
        bytes = verified.packet.data();
        size = verified.packet.size();
      }
      receiver_.Receive(bytes, size, now_us, static_cast<double>(now_us) / 1e6);
    }
  }
}

std::vector<v2x::SignalGroupState> SignalInput::Latest() const {
  std::lock_guard<std::mutex> lock(mu_);
  return receiver_.Latest();
}

std::map<int, warn::SignalInput> SignalInput::StatesAt(double t_s) const {
  std::map<int, warn::SignalInput> out;
  std::map<int, double> observed_s;  // per group, when its state was seen (the newest wins)
  for (const v2x::SignalGroupState& g : Latest()) {
    if (config_.intersection_id && g.intersection_id != *config_.intersection_id) continue;
    if (!(t_s - g.t_s <= config_.max_age_s) || g.t_s > t_s + 1.0) continue;  // stale / future
    const std::optional<warn::SignalState> state = warn::ParseSignalState(g.state);
    if (!state) continue;  // "unknown" (dark, flashing): no signal rule
    const auto seen = observed_s.find(g.group);
    if (seen != observed_s.end() && seen->second >= g.t_s) continue;
    observed_s[g.group] = g.t_s;
    warn::SignalInput in;
    in.state = *state;
    const std::optional<double> end_s = g.likely_end_s ? g.likely_end_s : g.min_end_s;
    if (end_s && std::isfinite(*end_s))
      in.next_change_us = static_cast<int64_t>(std::llround(*end_s * 1e6));
    out[g.group] = in;
  }
  return out;
}

v2x::sec::SecurityStats SignalInput::SecurityStats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return security_ ? security_->stats() : v2x::sec::SecurityStats{};
}

std::optional<v2x::Mapem> SignalInput::LatestMap() const {
  std::lock_guard<std::mutex> lock(mu_);
  return receiver_.LatestMap();
}

v2x::SignalReceiverStats SignalInput::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return receiver_.stats();
}

std::vector<uint16_t> SignalInput::Ports() const {
  std::vector<uint16_t> p;
  for (const auto& s : sockets_) p.push_back(s->port());
  return p;
}

std::string SignalInput::MetricsText() const {
  const v2x::SignalReceiverStats s = Stats();
  std::ostringstream o;
  o << "# HELP p2cws_mapem_spatem_total MAPEM / SPATEM datagrams received, by outcome\n"
       "# TYPE p2cws_mapem_spatem_total counter\n"
    << "p2cws_mapem_spatem_total{outcome=\"received\"} " << s.received << "\n"
    << "p2cws_mapem_spatem_total{outcome=\"mapem_accepted\"} " << s.mapem_accepted << "\n"
    << "p2cws_mapem_spatem_total{outcome=\"spatem_accepted\"} " << s.spatem_accepted << "\n"
    << "p2cws_mapem_spatem_total{outcome=\"rejected\"} " << s.rejected_total() << "\n";
  o << "# HELP p2cws_mapem_spatem_rejected_total Rejected MAPEM / SPATEM datagrams by reason\n"
       "# TYPE p2cws_mapem_spatem_rejected_total counter\n";
  for (size_t i = 1; i < s.rejected.size(); ++i) {
    o << "p2cws_mapem_spatem_rejected_total{reason=\""
      << v2x::SignalRejectReasonName(static_cast<v2x::SignalRejectReason>(i)) << "\"} "
      << s.rejected[i] << "\n";
  }
  if (secured()) o << SecurityMetricsText(SecurityStats(), "p2cws_mapem_spatem_security");
  return o.str();
}

}  // namespace p2cws::service
