#include "v2x/geonet.h"

#include <algorithm>
#include <cstdio>

namespace p2cws::v2x {

namespace {

constexpr uint8_t kGnVersion = 1;
constexpr uint8_t kBasicNhCommon = 1;
constexpr uint8_t kBasicNhSecured = 2;
constexpr uint8_t kCommonNhBtpA = 1;
constexpr uint8_t kCommonNhBtpB = 2;
constexpr uint8_t kHeaderTypeTsb = 5;
constexpr uint8_t kHeaderSubtypeShb = 0;
constexpr int64_t kLifetimeBaseMs[4] = {50, 1000, 10000, 100000};

void Put16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v >> 8));
  b.push_back(static_cast<uint8_t>(v));
}
void Put32(std::vector<uint8_t>& b, uint32_t v) {
  Put16(b, static_cast<uint16_t>(v >> 16));
  Put16(b, static_cast<uint16_t>(v));
}
uint16_t Get16(const uint8_t* p) { return static_cast<uint16_t>(p[0] << 8 | p[1]); }
uint32_t Get32(const uint8_t* p) {
  return static_cast<uint32_t>(Get16(p)) << 16 | static_cast<uint32_t>(Get16(p + 2));
}

}  // namespace

uint8_t EncodeGnLifetime(int64_t lifetime_ms) {
  if (lifetime_ms <= 0) lifetime_ms = kLifetimeBaseMs[0];
  for (int base = 0; base < 4; ++base) {
    const int64_t mult = (lifetime_ms + kLifetimeBaseMs[base] - 1) / kLifetimeBaseMs[base];
    if (mult <= 63) return static_cast<uint8_t>(mult << 2 | base);
  }
  return static_cast<uint8_t>(63 << 2 | 3);
}

int64_t DecodeGnLifetimeMs(uint8_t field) { return (field >> 2) * kLifetimeBaseMs[field & 3]; }

std::vector<uint8_t> BuildShbBtpB(const GnConfig& config, const GnPositionVector& pv,
                                  int64_t its_ms, uint16_t destination_port,
                                  const std::vector<uint8_t>& payload, uint8_t traffic_class,
                                  int64_t lifetime_ms) {
  const size_t gn_payload = 4 + payload.size();  // BTP-B header + message
  if (gn_payload > 0xFFFF) throw core::Error("GeoNetworking: payload too large");
  std::vector<uint8_t> b;
  b.reserve(kGnShbBtpHeaderBytes + payload.size());
  // Basic header.
  b.push_back(static_cast<uint8_t>(kGnVersion << 4 | kBasicNhCommon));
  b.push_back(0);
  b.push_back(EncodeGnLifetime(lifetime_ms));
  b.push_back(config.remaining_hop_limit);
  // Common header.
  b.push_back(static_cast<uint8_t>(kCommonNhBtpB << 4));
  b.push_back(static_cast<uint8_t>(kHeaderTypeTsb << 4 | kHeaderSubtypeShb));
  b.push_back(traffic_class & 0x3F);  // SCF 0, channel offload 0, TC ID
  b.push_back(config.mobile ? 0x80 : 0x00);
  Put16(b, static_cast<uint16_t>(gn_payload));
  b.push_back(1);  // maximum hop limit: single hop
  b.push_back(0);
  // SHB extended header: source long position vector.
  const uint16_t addr_hi = static_cast<uint16_t>((config.manually_configured_address ? 0x8000 : 0) |
                                                 (config.station_type & 0x1F) << 10);
  Put16(b, addr_hi);
  for (uint8_t m : config.mid) b.push_back(m);
  Put32(b, static_cast<uint32_t>(its_ms & 0xFFFFFFFF));
  Put32(b, static_cast<uint32_t>(pv.latitude));
  Put32(b, static_cast<uint32_t>(pv.longitude));
  const int speed = std::max(-16384, std::min(16383, pv.speed_cm_s));  // 15-bit signed
  Put16(b, static_cast<uint16_t>((pv.position_accurate ? 0x8000 : 0) | (speed & 0x7FFF)));
  Put16(b, static_cast<uint16_t>(pv.heading_0_1deg));
  Put32(b, 0);  // media-dependent data (DCC-MCO): not used
  // BTP-B header.
  Put16(b, destination_port);
  Put16(b, 0);  // destination port info
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

std::vector<uint8_t> WrapEthernet(const GnConfig& config, const std::vector<uint8_t>& gn_packet) {
  std::vector<uint8_t> f;
  f.reserve(kEthernetHeaderBytes + gn_packet.size());
  for (int i = 0; i < 6; ++i) f.push_back(0xFF);
  for (uint8_t m : config.mid) f.push_back(m);
  Put16(f, kEtherTypeGeoNetworking);
  f.insert(f.end(), gn_packet.begin(), gn_packet.end());
  return f;
}

GnBtpPacket ParseGnBtp(const uint8_t* d, size_t size) {
  if (size < 4) throw GnError(GnFailure::kTruncated, "GeoNetworking: no basic header");
  GnBtpPacket p;
  p.gn_version = d[0] >> 4;
  const uint8_t basic_nh = d[0] & 0x0F;
  if (p.gn_version != kGnVersion) {
    throw GnError(GnFailure::kWrongVersion,
                  "GeoNetworking: version " + std::to_string(p.gn_version) + ", expected 1");
  }
  if (basic_nh == kBasicNhSecured) {
    throw GnError(GnFailure::kSecured, "GeoNetworking: secured packet (not supported)");
  }
  if (basic_nh != kBasicNhCommon) {
    throw GnError(GnFailure::kUnsupported,
                  "GeoNetworking: basic next header " + std::to_string(basic_nh));
  }
  p.lifetime_ms = DecodeGnLifetimeMs(d[2]);
  p.remaining_hop_limit = d[3];
  if (size < 12) throw GnError(GnFailure::kTruncated, "GeoNetworking: no common header");
  const uint8_t* c = d + 4;
  const uint8_t common_nh = c[0] >> 4;
  const uint8_t ht = c[1] >> 4, hst = c[1] & 0x0F;
  if (ht != kHeaderTypeTsb || hst != kHeaderSubtypeShb) {
    throw GnError(GnFailure::kUnsupported, "GeoNetworking: header type " + std::to_string(ht) +
                                               "/" + std::to_string(hst) + ", expected SHB (5/0)");
  }
  if (common_nh != kCommonNhBtpB) {
    throw GnError(GnFailure::kUnsupported,
                  common_nh == kCommonNhBtpA
                      ? std::string("GeoNetworking: BTP-A (interactive) not accepted")
                      : "GeoNetworking: common next header " + std::to_string(common_nh));
  }
  p.traffic_class = c[2] & 0x3F;
  const size_t payload_length = Get16(c + 4);
  if (size < 40) throw GnError(GnFailure::kTruncated, "GeoNetworking: SHB header truncated");
  const uint8_t* s = d + 12;
  p.source_station_type = static_cast<uint8_t>((s[0] >> 2) & 0x1F);
  for (int i = 0; i < 6; ++i) p.source_mid[i] = s[2 + i];
  p.tst_ms = Get32(s + 8);
  p.source_position.latitude = static_cast<int32_t>(Get32(s + 12));
  p.source_position.longitude = static_cast<int32_t>(Get32(s + 16));
  const uint16_t pai_speed = Get16(s + 20);
  p.source_position.position_accurate = (pai_speed & 0x8000) != 0;
  int speed = pai_speed & 0x7FFF;
  if (speed & 0x4000) speed -= 0x8000;  // 15-bit two's complement
  p.source_position.speed_cm_s = speed;
  p.source_position.heading_0_1deg = Get16(s + 22);
  const size_t header_end = 40;
  if (size - header_end < payload_length) {
    throw GnError(GnFailure::kTruncated, "GeoNetworking: payload length " +
                                             std::to_string(payload_length) + ", only " +
                                             std::to_string(size - header_end) + " octets left");
  }
  if (size - header_end > payload_length) {
    throw GnError(GnFailure::kTrailing,
                  "GeoNetworking: " + std::to_string(size - header_end - payload_length) +
                      " octets after the payload");
  }
  if (payload_length < 4) throw GnError(GnFailure::kTruncated, "BTP-B: header truncated");
  const uint8_t* btp = d + header_end;
  p.destination_port = Get16(btp);
  p.destination_port_info = Get16(btp + 2);
  p.payload = btp + 4;
  p.payload_size = payload_length - 4;
  return p;
}

GnBtpPacket ParseEthernetGnBtp(const uint8_t* data, size_t size) {
  if (size < kEthernetHeaderBytes) throw GnError(GnFailure::kTruncated, "Ethernet: truncated");
  const uint16_t type = Get16(data + 12);
  if (type != kEtherTypeGeoNetworking) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%04x", type);
    throw GnError(GnFailure::kNotGeoNetworking,
                  std::string("Ethernet: ethertype 0x") + hex + " is not GeoNetworking (0x8947)");
  }
  return ParseGnBtp(data + kEthernetHeaderBytes, size - kEthernetHeaderBytes);
}

}  // namespace p2cws::v2x
