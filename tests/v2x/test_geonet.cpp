// GeoNetworking SHB / BTP-B framing: build -> parse, and every malformed form the parser must
// refuse with the right reason (never reading past the buffer).
#include <gtest/gtest.h>

#include "v2x/geonet.h"

namespace p2cws::v2x {
namespace {

std::vector<uint8_t> SamplePacket(const std::vector<uint8_t>& payload = {1, 2, 3}) {
  GnConfig gn;
  gn.station_type = 5;
  gn.mid = {0x0a, 1, 2, 3, 4, 5};
  gn.mobile = true;
  GnPositionVector pv;
  pv.latitude = -338688000;  // Sydney: negative latitude
  pv.longitude = 1512093000;
  pv.speed_cm_s = -250;  // reversing
  pv.heading_0_1deg = 3599;
  return BuildShbBtpB(gn, pv, 0x1234567890LL, kBtpPortCam, payload, 2, 1000);
}

GnFailure FailureOf(const std::vector<uint8_t>& pkt) {
  try {
    ParseGnBtp(pkt.data(), pkt.size());
  } catch (const GnError& e) {
    return e.failure();
  }
  ADD_FAILURE() << "parsed a malformed packet";
  return GnFailure::kUnsupported;
}

TEST(GeoNet, LifetimeField) {
  EXPECT_EQ(EncodeGnLifetime(2000), 40 << 2 | 0);  // 40 x 50 ms
  EXPECT_EQ(EncodeGnLifetime(1000), 20 << 2 | 0);
  EXPECT_EQ(EncodeGnLifetime(60000), 60 << 2 | 1);  // 60 x 1 s (GN default lifetime)
  EXPECT_EQ(EncodeGnLifetime(100000), 10 << 2 | 2);
  EXPECT_EQ(EncodeGnLifetime(3000001), 31 << 2 | 3);   // rounded up: 31 x 100 s
  EXPECT_EQ(EncodeGnLifetime(10000000), 63 << 2 | 3);  // clamped to 6300 s
  EXPECT_EQ(DecodeGnLifetimeMs(10 << 2 | 2), 100000);
  EXPECT_EQ(DecodeGnLifetimeMs(EncodeGnLifetime(2500)), 2500);  // 50 x 50 ms
}

TEST(GeoNet, BuildThenParse) {
  const std::vector<uint8_t> pkt = SamplePacket();
  ASSERT_EQ(pkt.size(), kGnShbBtpHeaderBytes + 3);
  const GnBtpPacket p = ParseGnBtp(pkt.data(), pkt.size());
  EXPECT_EQ(p.gn_version, 1);
  EXPECT_EQ(p.lifetime_ms, 1000);
  EXPECT_EQ(p.remaining_hop_limit, 1);
  EXPECT_EQ(p.traffic_class, 2);
  EXPECT_EQ(p.source_station_type, 5);
  EXPECT_EQ(p.source_mid[5], 5);
  EXPECT_EQ(p.tst_ms, 0x34567890u);  // mod 2^32
  EXPECT_EQ(p.source_position.latitude, -338688000);
  EXPECT_EQ(p.source_position.longitude, 1512093000);
  EXPECT_EQ(p.source_position.speed_cm_s, -250);
  EXPECT_EQ(p.source_position.heading_0_1deg, 3599);
  EXPECT_EQ(p.destination_port, kBtpPortCam);
  ASSERT_EQ(p.payload_size, 3u);
  EXPECT_EQ(p.payload[2], 3);
  // The same packet inside an Ethernet frame.
  GnConfig gn;
  const std::vector<uint8_t> frame = WrapEthernet(gn, pkt);
  EXPECT_EQ(frame[12], 0x89);
  EXPECT_EQ(frame[13], 0x47);
  EXPECT_EQ(ParseEthernetGnBtp(frame.data(), frame.size()).payload_size, 3u);
}

TEST(GeoNet, MalformedPacketsAreRefusedByReason) {
  const std::vector<uint8_t> good = SamplePacket();
  // Truncated at every length: never a crash, always "truncated".
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<uint8_t> cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(FailureOf(cut), GnFailure::kTruncated) << n;
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_EQ(FailureOf(longer), GnFailure::kTrailing);

  std::vector<uint8_t> v0 = good;
  v0[0] = 0x01;  // version 0
  EXPECT_EQ(FailureOf(v0), GnFailure::kWrongVersion);
  std::vector<uint8_t> v2 = good;
  v2[0] = 0x21;  // version 2
  EXPECT_EQ(FailureOf(v2), GnFailure::kWrongVersion);
  std::vector<uint8_t> secured = good;
  secured[0] = 0x12;  // basic next header: secured packet
  EXPECT_EQ(FailureOf(secured), GnFailure::kSecured);
  std::vector<uint8_t> btpa = good;
  btpa[4] = 0x10;  // common next header: BTP-A
  EXPECT_EQ(FailureOf(btpa), GnFailure::kUnsupported);
  std::vector<uint8_t> gbc = good;
  gbc[5] = 0x40;  // header type 4 (GeoBroadcast circle)
  EXPECT_EQ(FailureOf(gbc), GnFailure::kUnsupported);
  std::vector<uint8_t> short_btp = SamplePacket({});
  short_btp[8] = 0;
  short_btp[9] = 2;  // payload length 2 < BTP header
  short_btp.resize(short_btp.size() - 2);
  EXPECT_EQ(FailureOf(short_btp), GnFailure::kTruncated);

  std::vector<uint8_t> frame = WrapEthernet(GnConfig{}, good);
  frame[12] = 0x08;
  frame[13] = 0x00;  // IPv4
  try {
    ParseEthernetGnBtp(frame.data(), frame.size());
    ADD_FAILURE() << "IPv4 frame parsed as GeoNetworking";
  } catch (const GnError& e) {
    EXPECT_EQ(e.failure(), GnFailure::kNotGeoNetworking);
    EXPECT_NE(std::string(e.what()).find("0800"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace p2cws::v2x
