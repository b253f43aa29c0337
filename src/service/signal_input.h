// MAPEM / SPATEM in (docs/V2X.md "MAPEM / SPATEM in"): a thread receiving UDP GeoNetworking/BTP
// datagrams on `v2x.mapem_listen_port` and / or `v2x.spatem_listen_port` (one socket when they
// are the same port: the BTP destination port 2003 / 2004 tells the messages apart), decoding
// and validating each (v2x/signal_receiver.h). The latest SignalGroupState per signal group and
// the latest MAPEM are kept; bad datagrams are counted on /metrics.
//
// Security: with `v2x.security` every datagram first passes a v2x::sec::SecuredReceiver (the
// CAMs' checks: signature, chain, validity, region, ITS-AID 138 MAPEM / 137 SPATEM against the
// BTP port); refused ones are counted by reason and never reach the decoder.
//
// The warning engine reads it as a warn::SignalSource (UNIX seconds): the states of the site's
// intersection (`intersection_id`, or every intersection heard when unset), each at most
// `max_age_s` old, so a controller that falls silent leaves the engine without signal rules
// rather than with a stale red or green; likelyTime (else minEndTime) is next_change_us.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "v2x/security/secured.h"
#include "v2x/signal_receiver.h"
#include "warn/signals.h"

namespace p2cws::v2x {
class UdpReceiver;
}  // namespace p2cws::v2x

namespace p2cws::service {

struct SignalInputConfig {
  std::optional<int> intersection_id;  // IntersectionReferenceID.id of the site; unset: any
  double max_age_s = 2.5;  // a state not refreshed for longer is dropped (SPATEMs come at 1-10 Hz)
};

class SignalInput : public warn::SignalSource {
 public:
  // Binds `bind` on each non-zero port (core::Error when it cannot). The SignalGroupState times
  // are UNIX seconds (t_s = receive time). `security`: null = unsigned input as today.
  SignalInput(const std::string& bind, int mapem_port, int spatem_port,
              std::unique_ptr<v2x::sec::SecuredReceiver> security = nullptr,
              SignalInputConfig config = {});
  ~SignalInput() override;  // stops and joins the thread
  SignalInput(const SignalInput&) = delete;
  SignalInput& operator=(const SignalInput&) = delete;
  void Stop();
  // From any thread: the latest state of every signal group, the latest MAPEM, the counters.
  std::vector<v2x::SignalGroupState> Latest() const;
  std::optional<v2x::Mapem> LatestMap() const;
  v2x::SignalReceiverStats Stats() const;
  // The signature checks' counters (all zero without security).
  v2x::sec::SecurityStats SecurityStats() const;
  bool secured() const { return security_ != nullptr; }
  // warn::SignalSource: the fresh states of the configured intersection at UNIX time t_s.
  std::map<int, warn::SignalInput> StatesAt(double t_s) const override;
  // Prometheus text: p2cws_mapem_spatem_total{outcome}, p2cws_mapem_spatem_rejected_total{reason},
  // with security p2cws_mapem_spatem_security_total{outcome} and ..._security_rejected_total.
  std::string MetricsText() const;
  // Bound ports (tests bind port 0 ... they pass the real ports).
  std::vector<uint16_t> Ports() const;

 private:
  void Loop();
  std::vector<std::unique_ptr<v2x::UdpReceiver>> sockets_;
  SignalInputConfig config_;
  mutable std::mutex mu_;
  v2x::SignalReceiver receiver_;                         // guarded by mu_
  std::unique_ptr<v2x::sec::SecuredReceiver> security_;  // guarded by mu_
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace p2cws::service
