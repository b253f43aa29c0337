// MAPEM / SPATEM in (docs/V2X.md "MAPEM / SPATEM in"): a thread receiving UDP GeoNetworking/BTP
// datagrams on `v2x.mapem_listen_port` and / or `v2x.spatem_listen_port` (one socket when they
// are the same port: the BTP destination port 2003 / 2004 tells the messages apart), decoding
// and validating each (v2x/signal_receiver.h). The latest SignalGroupState per signal group and
// the latest MAPEM are kept for the warning engine; bad datagrams are counted on /metrics.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "v2x/signal_receiver.h"

namespace p2cws::v2x {
class UdpReceiver;
}  // namespace p2cws::v2x

namespace p2cws::service {

class SignalInput {
 public:
  // Binds `bind` on each non-zero port (core::Error when it cannot). The SignalGroupState times
  // are UNIX seconds (t_s = receive time).
  SignalInput(const std::string& bind, int mapem_port, int spatem_port);
  ~SignalInput();  // stops and joins the thread
  SignalInput(const SignalInput&) = delete;
  SignalInput& operator=(const SignalInput&) = delete;
  void Stop();
  // From any thread: the latest state of every signal group, the latest MAPEM, the counters.
  std::vector<v2x::SignalGroupState> Latest() const;
  std::optional<v2x::Mapem> LatestMap() const;
  v2x::SignalReceiverStats Stats() const;
  // Prometheus text: p2cws_mapem_spatem_total{outcome}, p2cws_mapem_spatem_rejected_total{reason}.
  std::string MetricsText() const;
  // Bound ports (tests bind port 0 ... they pass the real ports).
  std::vector<uint16_t> Ports() const;

 private:
  void Loop();
  std::vector<std::unique_ptr<v2x::UdpReceiver>> sockets_;
  mutable std::mutex mu_;
  v2x::SignalReceiver receiver_;  // guarded by mu_
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace p2cws::service
