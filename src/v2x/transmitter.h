// V2xTransmitter — the RSU's V2X output: DenmService + CpmService, UPER encoding and
// GeoNetworking SHB / BTP-B framing, refusing to send while the clock is not synchronised.
// V2xOutput delivers the result to a UDP forwarder and/or a pcap file.
//
// Inputs per Tick: UTC `now_utc_us`, the clock status, the warning engine's events since the
//   last tick and every object perceived now (plain structs, inputs.h).
// Output: the datagrams to send now — each a complete GeoNetworking packet (the UDP payload to
//   the RSU radio) with what it carries. Deterministic for a given input sequence.
// Failure handling: an unsynchronised clock, an invalid time (before 2004) or a message that
//   fails to encode is counted and skipped; Tick never throws. The services keep their state
//   while unsynchronised, so conflicts still expire and cancel on time.
//
//   V2xConfig cfg;  cfg.station_id = 77;  cfg.reference.site_origin = {48.1, 11.5, 520};
//   V2xTransmitter tx(cfg);                           // throws core::Error on bad config
//   V2xOutput out("192.0.2.10", 4400, "out/v2x.pcap", cfg.gn);
//   out.Deliver(tx.Tick(now_us, ClockStatus::kSynchronised, events, objects));
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "v2x/cpm_service.h"
#include "v2x/denm_service.h"
#include "v2x/geonet.h"
#include "v2x/its_time.h"
#include "v2x/pcap.h"
#include "v2x/udp.h"

namespace p2cws::v2x {

// Secures a finished unsecured GeoNetworking packet (basic header .. message): returns the
// secured packet (basic header with next header "secured", then the Ieee1609Dot2Data that carries
// the common header .. message). Implemented by v2x/security (Its1609Signer); called on the
// thread that calls V2xTransmitter::Tick. Throws core::Error when it cannot sign (counted).
class PacketSigner {
 public:
  // kMapem / kSpatem: what a traffic-light controller sends (tests and labs sign them too).
  enum class Message { kCam, kDenm, kCpm, kMapem, kSpatem };
  virtual ~PacketSigner() = default;
  virtual std::vector<uint8_t> Secure(Message message, int64_t utc_us,
                                      const std::vector<uint8_t>& unsecured_packet) = 0;
  // "signed (AT <HashedId8>)" for status and summaries.
  virtual std::string Describe() const = 0;
};

struct V2xConfig {
  uint32_t station_id = 1;  // the RSU's ITS station id (ItsPduHeader, actionID)
  RsuReference reference;
  GnConfig gn;
  DenmServiceConfig denm;
  CpmServiceConfig cpm;
  bool send_denm = true;
  bool send_cpm = true;
  int64_t cpm_gn_lifetime_ms = 1000;  // GN lifetime of a CPM; a DENM's is its validity
  // Signs every message when set (docs/V2X.md, "Security"); unsigned when null.
  std::shared_ptr<PacketSigner> signer;
};

struct OutgoingMessage {
  enum class Kind { kDenm, kCpm };
  Kind kind = Kind::kDenm;
  int64_t t_us = 0;                // UTC generation time
  std::vector<uint8_t> gn_packet;  // basic header .. message: the UDP payload
  // DENM only:
  uint64_t conflict_id = 0;
  ActionId action_id;
  bool termination = false;
  // CPM only:
  int objects = 0;
};

struct V2xTransmitterStats {
  int64_t denm_sent = 0;
  int64_t cpm_sent = 0;
  int64_t suppressed_unsynchronised = 0;  // messages not sent: clock not synchronised
  int64_t invalid_time = 0;               // ticks skipped: time before 2004 / out of range
  int64_t encode_failures = 0;
  int64_t sign_failures = 0;  // messages not sent: the signer failed
};

class V2xTransmitter {
 public:
  explicit V2xTransmitter(const V2xConfig& config);
  std::vector<OutgoingMessage> Tick(int64_t now_utc_us, ClockStatus clock,
                                    const std::vector<HazardEvent>& events,
                                    const std::vector<PerceivedObject>& objects);
  const V2xTransmitterStats& stats() const { return stats_; }
  const DenmService& denm() const { return denm_; }
  const CpmService& cpm() const { return cpm_; }
  const V2xConfig& config() const { return config_; }

 private:
  // Signs `packet` in place when a signer is configured; false (counted) when signing failed.
  bool Secure(PacketSigner::Message message, int64_t utc_us, std::vector<uint8_t>* packet);
  V2xConfig config_;
  RsuGeo geo_;
  DenmService denm_;
  CpmService cpm_;
  GnPositionVector source_pv_;
  V2xTransmitterStats stats_;
};

// Sends datagrams to the RSU's forwarding address and/or records them (as Ethernet frames) in a
// pcap file. Either may be left out (empty host / empty path).
class V2xOutput {
 public:
  V2xOutput(const std::string& udp_host, uint16_t udp_port, const std::string& pcap_path,
            const GnConfig& gn);
  void Deliver(const std::vector<OutgoingMessage>& messages);
  int64_t udp_failures() const { return udp_ ? udp_->failed() : 0; }

 private:
  GnConfig gn_;
  std::unique_ptr<UdpSender> udp_;
  std::unique_ptr<PcapWriter> pcap_;
};

}  // namespace p2cws::v2x
