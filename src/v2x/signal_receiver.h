// SignalReceiver — MAPEM / SPATEM datagrams (GeoNetworking / BTP-B, as CAMs arrive) to the
// latest intersection map and the latest SignalGroupState per signal group, dropping and
// counting everything malformed (docs/V2X.md "MAPEM / SPATEM in").
//
// Checks, in order: size cap; GeoNetworking version 1, unsecured SHB, BTP-B, lengths consistent;
// BTP destination port 2003 (MAPEM) or 2004 (SPATEM) — one socket may carry both; ItsPduHeader
// protocolVersion 2 and the messageID of the port (5 MAPEM / 4 SPATEM); full UPER decode; for a
// SPATEM whose IntersectionState carries moy + timeStamp, freshness against the receiver clock (at
// most max_future_ms ahead, max_age_ms behind). Never throws from Receive().
//
//   SignalReceiver rx;
//   rx.Receive(buf, n, now_utc_us, now_utc_us / 1e6);
//   for (const SignalGroupState& g : rx.Latest()) ...   // one per (intersection, group)
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "v2x/cam_receiver.h"
#include "v2x/mapem.h"
#include "v2x/signal_phase.h"

namespace p2cws::v2x {

enum class SignalRejectReason {
  kNone = 0,
  kOversized,
  kGnTruncated,
  kGnTrailing,
  kGnWrongVersion,
  kGnSecured,
  kGnUnsupported,
  kNotSignalPort,   // BTP-B destination port neither 2003 nor 2004
  kWrongMessageId,  // messageID not the port's (5 on 2003, 4 on 2004)
  kWrongVersion,    // ItsPduHeader protocolVersion != 2
  kTruncated,
  kConstraint,
  kTrailing,
  kUnsupportedEncoding,
  kFuture,  // SPATEM moy/timeStamp more than max_future_ms ahead of now
  kStale,   // ... more than max_age_ms behind
  kCount
};
const char* SignalRejectReasonName(SignalRejectReason r);

struct SignalReceiverConfig {
  Framing framing = Framing::kGeoNetworking;
  size_t max_datagram_bytes = 1400;
  int64_t max_future_ms = 500;  // SPAT timeStamps are ms within the minute of a TLC clock
  int64_t max_age_ms = 2000;
  size_t max_groups = 1024;  // (intersection, group) states kept; new ones beyond are dropped
};

struct SignalReceiverStats {
  int64_t received = 0;
  int64_t mapem_accepted = 0;
  int64_t spatem_accepted = 0;
  std::array<int64_t, static_cast<size_t>(SignalRejectReason::kCount)> rejected{};
  int64_t rejected_total() const;
};

class SignalReceiver {
 public:
  struct Result {
    uint8_t message_id = 0;  // kMessageIdMapem / kMessageIdSpatem when accepted
    SignalRejectReason reason = SignalRejectReason::kNone;
    std::string detail;
  };
  explicit SignalReceiver(const SignalReceiverConfig& config = {}) : config_(config) {}

  // `t_s`: the instant `now_utc_us` on the caller's clock (the SignalGroupState times).
  Result Receive(const uint8_t* datagram, size_t size, int64_t now_utc_us, double t_s);

  // The latest state of every (intersection, signal group) seen, in that order.
  std::vector<SignalGroupState> Latest() const;
  // The latest MAPEM (nullopt before the first).
  const std::optional<Mapem>& LatestMap() const { return map_; }
  const SignalReceiverStats& stats() const { return stats_; }

 private:
  Result Process(const uint8_t* datagram, size_t size, int64_t now_utc_us, double t_s);
  SignalReceiverConfig config_;
  SignalReceiverStats stats_;
  std::optional<Mapem> map_;
  std::map<std::pair<int, int>, SignalGroupState> groups_;
};

}  // namespace p2cws::v2x
