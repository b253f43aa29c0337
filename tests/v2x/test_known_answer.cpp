// Known-answer tests: one small message and one GeoNetworking header, encoded by P2CWS and
// compared byte for byte with layouts derived by hand from the ASN.1 structure and the packet
// format (no code of ours involved in the expected bytes).
#include <gtest/gtest.h>

#include "v2x/denm.h"
#include "v2x/geonet.h"

namespace p2cws::v2x {
namespace {

std::vector<uint8_t> FromHex(const std::string& hex) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

// A termination DENM (management container only), derived field by field from EN 302 637-3
// V1.3.1 / TS 102 894-2 (ITS-Container v2). Constrained whole numbers take
// ceil(log2(ub - lb + 1)) bits holding value - lb (X.691 12.2.2); UPER has no alignment.
//
//   field                                        value          bits  bit string
//   ItsPduHeader.protocolVersion (0..255)        2              8     00000010
//   ItsPduHeader.messageID (0..255)              1 (denm)       8     00000001
//   ItsPduHeader.stationID (0..4294967295)       1              32    0...01
//   DENM presence bits: situation, location, alacarte            3     000
//   ManagementContainer extension bit                            1     0
//   presence: termination, relevanceDistance, relevanceTrafficDirection,
//             validityDuration (DEFAULT 600, here 2), transmissionInterval
//                                                              5     1 0 0 1 0
//   actionID.originatingStationID (0..2^32-1)    1              32    0...01
//   actionID.sequenceNumber (0..65535)           3              16    0...011
//   detectionTime (0..2^42-1)                    1000           42
//   referenceTime (0..2^42-1)                    1100           42
//   termination ENUMERATED {isCancellation, isNegation}: 0      1     0
//   eventPosition.latitude (-900000000..900000001): 0 -> 900000000 in 31 bits
//   eventPosition.longitude (-1800000000..1800000001): 0 -> 1800000000 in 32 bits
//   semiMajorConfidence, semiMinorConfidence (0..4095): 4095 unavailable, 12 bits each
//   semiMajorOrientation (0..3601): 3601 unavailable             12
//   altitudeValue (-100000..800001): 800001 unavailable -> 900001, 20 bits
//   altitudeConfidence ENUMERATED, 16 values, no extension: 15 unavailable, 4 bits
//   validityDuration (0..86400): 2                               17
//   stationType (0..255): 15 roadSideUnit                         8
//   total 338 bits -> 43 octets with 6 zero padding bits.
TEST(KnownAnswer, TerminationDenm) {
  Denm d;
  d.header = {2, kMessageIdDenm, 1};
  d.action_id = {1, 3};
  d.detection_time = 1000;
  d.reference_time = 1100;
  d.termination = Termination::kCancellation;
  d.event_position.latitude = 0;  // the rest of the position stays "unavailable"
  d.event_position.longitude = 0;
  d.validity_duration_s = 2;
  d.station_type = kStationRoadSideUnit;
  // The 338 bits above, concatenated and padded (Python: int(bits, 2) per octet).
  const std::vector<uint8_t> expected = FromHex(
      "02010000000109000000008001800000007d000000002261ad2748035a4e9007ffffff08eddd0f800083c0");
  EXPECT_EQ(EncodeDenm(d), expected);
  const Denm back = DecodeDenm(expected.data(), expected.size());
  EXPECT_EQ(back.action_id.sequence_number, 3);
  EXPECT_EQ(back.detection_time, 1000);
  EXPECT_EQ(back.reference_time, 1100);
  ASSERT_TRUE(back.termination.has_value());
  EXPECT_EQ(*back.termination, Termination::kCancellation);
  EXPECT_EQ(back.validity_duration_s, 2);
  EXPECT_FALSE(back.situation.has_value());
}

// SHB + BTP-B around a 2-octet payload, from EN 302 636-4-1 / 636-5-1 field by field:
//   basic header: version 1 | NH 1 = 0x11, reserved 0x00, lifetime 2 s = multiplier 40,
//     base 50 ms (0) = 40 << 2 | 0 = 0xA0, remaining hop limit 0x01
//   common header: NH 2 (BTP-B) << 4 = 0x20, HT 5 | HST 0 = 0x50, traffic class 0x00,
//     flags 0x00 (stationary), payload length 4 + 2 = 0x0006, max hop limit 0x01, reserved 0x00
//   source long position vector: GN_ADDR M=1, ST=15 (01111), 10 reserved bits 0 -> 1011 1100
//     0000 0000 = 0xBC00, MID 02:00:00:00:00:01; TST 627084805000 mod 2^32 = 19579784 =
//     0x012AC388; latitude 481371540 = 0x1CB12594; longitude 115761240 = 0x06E66058;
//     PAI 1, speed 0 = 0x8000; heading 0 = 0x0000; then DCC-MCO 0x00000000
//   BTP-B: destination port 2002 = 0x07D2, destination port info 0x0000; payload AA BB.
TEST(KnownAnswer, GeoNetworkingShbBtpB) {
  GnConfig gn;
  gn.station_type = 15;
  gn.mid = {0x02, 0, 0, 0, 0, 1};
  GnPositionVector pv;
  pv.latitude = 481371540;
  pv.longitude = 115761240;
  const std::vector<uint8_t> pkt =
      BuildShbBtpB(gn, pv, 627084805000, kBtpPortDenm, {0xAA, 0xBB}, kTrafficClassDenm, 2000);
  const std::vector<uint8_t> expected = FromHex(
      "1100a001"
      "2050000000060100"
      "bc00020000000001"
      "012ac388"
      "1cb12594"
      "06e66058"
      "80000000"
      "00000000"
      "07d20000"
      "aabb");
  EXPECT_EQ(pkt, expected);
}

}  // namespace
}  // namespace p2cws::v2x
