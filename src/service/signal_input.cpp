#include "service/signal_input.h"

#include <sstream>

#include "core/system.h"
#include "v2x/udp.h"

namespace p2cws::service {

SignalInput::SignalInput(const std::string& bind, int mapem_port, int spatem_port) {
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
      receiver_.Receive(d->bytes.data(), d->bytes.size(), now_us,
                        static_cast<double>(now_us) / 1e6);
    }
  }
}

std::vector<v2x::SignalGroupState> SignalInput::Latest() const {
  std::lock_guard<std::mutex> lock(mu_);
  return receiver_.Latest();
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
  return o.str();
}

}  // namespace p2cws::service
