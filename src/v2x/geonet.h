// GeoNetworking single-hop broadcast (EN 302 636-4-1 V1.4.1) carrying BTP-B (EN 302 636-5-1
// V2.2.1), the framing ETSI ITS-G5 and LTE-V2X stacks put around CAM, DENM and CPM; plus the
// Ethernet II frame (ethertype 0x8947) that pcap files and raw sockets use.
//
// Packet layout (all big-endian), 40 octets before the message:
//   Basic header (4):   version 1 | NH 1 (common header)   reserved   lifetime   RHL
//   Common header (8):  NH 2 (BTP-B) | reserved   HT 5 | HST 0 (TSB/SHB)   traffic class
//                       flags (bit 7: mobile)   payload length (2)   MHL   reserved
//   SHB header (28):    source long position vector (24): GN address (8: M, station type,
//                       reserved, 48-bit MID), TST (4, TAI ms mod 2^32), latitude (4),
//                       longitude (4, 0.1 micro-degree), PAI | speed (2, 0.01 m/s signed),
//                       heading (2, 0.1 deg); then 4 octets media-dependent data (DCC-MCO, 0)
//   BTP-B header (4):   destination port (2), destination port info (2)
//
//   GnConfig gn;  gn.station_type = kStationRoadSideUnit;  gn.mid = {0x02, 0, 0, 0, 0, 1};
//   std::vector<uint8_t> pkt = BuildShbBtpB(gn, pos, its_ms, kBtpPortDenm, denm_pdu);
//   GnBtpPacket p = ParseGnBtp(pkt.data(), pkt.size());  // throws GnError on any defect
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"

namespace p2cws::v2x {

constexpr uint16_t kBtpPortCam = 2001;
constexpr uint16_t kBtpPortDenm = 2002;
constexpr uint16_t kBtpPortMapem = 2003;   // TS 103 248: MAPEM
constexpr uint16_t kBtpPortSpatem = 2004;  // TS 103 248: SPATEM
constexpr uint16_t kBtpPortCpm = 2009;
constexpr uint16_t kEtherTypeGeoNetworking = 0x8947;
constexpr size_t kGnShbBtpHeaderBytes = 4 + 8 + 28 + 4;
constexpr size_t kEthernetHeaderBytes = 14;

// What the receiving side reports when a packet is not a well-formed unsecured SHB/BTP-B packet.
enum class GnFailure {
  kTruncated,         // shorter than its headers or than its payload length says
  kTrailing,          // longer than its payload length says
  kWrongVersion,      // GN basic header version other than 1
  kSecured,           // secured packet (basic NH 2): signature checking is not implemented
  kUnsupported,       // another next header, header type (GBC, beacon, ...) or BTP-A / IPv6
  kNotGeoNetworking,  // Ethernet frame with another ethertype
};

class GnError : public core::Error {
 public:
  GnError(GnFailure f, const std::string& what) : core::Error(what), failure_(f) {}
  GnFailure failure() const { return failure_; }

 private:
  GnFailure failure_;
};

// Traffic class IDs of the common header (TC ID -> ITS-G5 access category, EN 302 663).
constexpr uint8_t kTrafficClassDenm = 0;     // highest priority (AC_VO): safety warnings
constexpr uint8_t kTrafficClassCpm = 2;      // as CAM
constexpr uint8_t kTrafficClassMapSpat = 2;  // MAPEM / SPATEM: as CAM

struct GnConfig {
  uint8_t station_type = 15;  // ITS station type in the GN address (5 bits; the next 10 are 0)
  bool manually_configured_address = true;          // GN address M bit
  std::array<uint8_t, 6> mid{0x02, 0, 0, 0, 0, 1};  // 48-bit MID (a locally administered MAC)
  uint8_t remaining_hop_limit = 1;                  // SHB: 1
  bool mobile = false;                              // common header flag: an RSU is stationary
  // Ethernet framing (pcap / raw): source MAC is `mid`, destination the broadcast address.
};

// Source position vector of the sender (the RSU).
struct GnPositionVector {
  int32_t latitude = 0;           // 0.1 micro-degree
  int32_t longitude = 0;          // 0.1 micro-degree
  bool position_accurate = true;  // PAI
  int speed_cm_s = 0;             // signed, 0.01 m/s
  int heading_0_1deg = 0;         // 0..3600
};

// GN lifetime field: 6-bit multiplier, 2-bit base (50 ms, 1 s, 10 s, 100 s). Rounds up to the
// next representable value; at most 63 x 100 s.
uint8_t EncodeGnLifetime(int64_t lifetime_ms);
int64_t DecodeGnLifetimeMs(uint8_t field);

// Builds basic + common + SHB + BTP-B headers around `payload`.
std::vector<uint8_t> BuildShbBtpB(const GnConfig& config, const GnPositionVector& pv,
                                  int64_t its_ms, uint16_t destination_port,
                                  const std::vector<uint8_t>& payload, uint8_t traffic_class,
                                  int64_t lifetime_ms);
// Prepends an Ethernet II header (broadcast destination, source = config.mid, ethertype 0x8947).
std::vector<uint8_t> WrapEthernet(const GnConfig& config, const std::vector<uint8_t>& gn_packet);

struct GnBtpPacket {
  uint8_t gn_version = 0;
  int64_t lifetime_ms = 0;
  uint8_t remaining_hop_limit = 0;
  uint8_t traffic_class = 0;
  uint8_t source_station_type = 0;
  std::array<uint8_t, 6> source_mid{};
  uint32_t tst_ms = 0;  // TAI ms mod 2^32
  GnPositionVector source_position;
  uint16_t destination_port = 0;
  uint16_t destination_port_info = 0;
  const uint8_t* payload = nullptr;  // points into the parsed buffer
  size_t payload_size = 0;
};

// Parses an unsecured SHB + BTP-B packet starting at the basic header; every length field must
// agree with the buffer. Throws GnError.
GnBtpPacket ParseGnBtp(const uint8_t* data, size_t size);
// Strips an Ethernet II header with ethertype 0x8947, then ParseGnBtp.
GnBtpPacket ParseEthernetGnBtp(const uint8_t* data, size_t size);

}  // namespace p2cws::v2x
