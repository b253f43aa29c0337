#include "v2x/transmitter.h"

#include <exception>

#include "v2x/cpm.h"
#include "v2x/denm.h"

namespace p2cws::v2x {

V2xTransmitter::V2xTransmitter(const V2xConfig& config)
    : config_(config),
      geo_(config.reference),
      denm_(config.denm, config.station_id, geo_),
      cpm_(config.cpm, config.station_id, geo_) {
  const ReferencePosition rp = geo_.RsuPosition();
  source_pv_.latitude = rp.latitude;
  source_pv_.longitude = rp.longitude;
  source_pv_.position_accurate = true;
  source_pv_.speed_cm_s = 0;
  source_pv_.heading_0_1deg = 0;
}

std::vector<OutgoingMessage> V2xTransmitter::Tick(int64_t now_utc_us, ClockStatus clock,
                                                  const std::vector<HazardEvent>& events,
                                                  const std::vector<PerceivedObject>& objects) {
  std::vector<OutgoingMessage> out;
  int64_t now_its = 0;
  std::vector<DenmOut> denms;
  std::vector<Cpm> cpms;
  try {
    now_its = TimestampItsFromUtcUs(now_utc_us);
    if (config_.send_denm) denms = denm_.Tick(now_utc_us, events);
    if (config_.send_cpm) cpms = cpm_.Tick(now_utc_us, objects);
  } catch (const std::exception&) {
    ++stats_.invalid_time;  // a time before 2004 (or an event stamped so): nothing can be sent
    return out;
  }
  if (clock != ClockStatus::kSynchronised) {
    stats_.suppressed_unsynchronised += static_cast<int64_t>(denms.size() + cpms.size());
    return out;
  }
  for (const DenmOut& d : denms) {
    try {
      OutgoingMessage m;
      m.kind = OutgoingMessage::Kind::kDenm;
      m.t_us = now_utc_us;
      m.conflict_id = d.conflict_id;
      m.action_id = d.denm.action_id;
      m.termination = d.denm.termination.has_value();
      m.gn_packet = BuildShbBtpB(config_.gn, source_pv_, now_its, kBtpPortDenm, EncodeDenm(d.denm),
                                 kTrafficClassDenm, 1000LL * config_.denm.validity_duration_s);
      if (!Secure(PacketSigner::Message::kDenm, now_utc_us, &m.gn_packet)) continue;
      out.push_back(std::move(m));
      ++stats_.denm_sent;
    } catch (const std::exception&) {
      ++stats_.encode_failures;
    }
  }
  for (const Cpm& c : cpms) {
    try {
      OutgoingMessage m;
      m.kind = OutgoingMessage::Kind::kCpm;
      m.t_us = now_utc_us;
      m.objects = static_cast<int>(c.perceived_objects.size());
      m.gn_packet = BuildShbBtpB(config_.gn, source_pv_, now_its, kBtpPortCpm, EncodeCpm(c),
                                 kTrafficClassCpm, config_.cpm_gn_lifetime_ms);
      if (!Secure(PacketSigner::Message::kCpm, now_utc_us, &m.gn_packet)) continue;
      out.push_back(std::move(m));
      ++stats_.cpm_sent;
    } catch (const std::exception&) {
      ++stats_.encode_failures;
    }
  }
  return out;
}

bool V2xTransmitter::Secure(PacketSigner::Message message, int64_t utc_us,
                            std::vector<uint8_t>* packet) {
  if (!config_.signer) return true;
  try {
    *packet = config_.signer->Secure(message, utc_us, *packet);
    return true;
  } catch (const std::exception&) {
    ++stats_.sign_failures;
    return false;
  }
}

V2xOutput::V2xOutput(const std::string& udp_host, uint16_t udp_port, const std::string& pcap_path,
                     const GnConfig& gn)
    : gn_(gn) {
  if (!udp_host.empty()) udp_ = std::make_unique<UdpSender>(udp_host, udp_port);
  if (!pcap_path.empty()) pcap_ = std::make_unique<PcapWriter>(pcap_path);
}

void V2xOutput::Deliver(const std::vector<OutgoingMessage>& messages) {
  for (const OutgoingMessage& m : messages) {
    if (udp_) udp_->Send(m.gn_packet);
    if (pcap_) pcap_->Write(m.t_us, WrapEthernet(gn_, m.gn_packet));
  }
}

}  // namespace p2cws::v2x
