// MAPEM / SPATEM interoperability with Wireshark 4.0's ITS dissector (Debian package `tshark`,
// an implementation nobody here wrote): the sample intersection and signal states, framed in
// GeoNetworking / BTP-B to ports 2003 / 2004 and written to a pcap, dissect as MAPEM / SPATEM
// with the values we encoded and without a malformed or expert-flagged field.
//
// Without tshark the test skips with a message, unless P2CWS_REQUIRE_DATA=1 (CI), where it fails.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/tshark.h"
#include "mapem_samples.h"
#include "v2x/geonet.h"
#include "v2x/pcap.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using p2cws::testing::TsharkFields;

std::string WriteMapSpatPcap() {
  const std::string dir = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out";
  std::filesystem::create_directories(dir);
  std::string path = dir + "/mapem_spatem.pcap";
  GnConfig gn;
  GnPositionVector pv;
  pv.latitude = 481371540;
  pv.longitude = 115761240;
  PcapWriter pcap(path);
  const int64_t t0 = testing::kTestEpochUs;
  pcap.Write(t0, WrapEthernet(gn, BuildShbBtpB(gn, pv, 627084805000, kBtpPortMapem,
                                               EncodeMapem(testing::SampleIntersectionMapem()),
                                               kTrafficClassMapSpat, 1000)));
  pcap.Write(t0 + 100000, WrapEthernet(gn, BuildShbBtpB(gn, pv, 627084805100, kBtpPortSpatem,
                                                        EncodeSpatem(testing::SampleSpatem()),
                                                        kTrafficClassMapSpat, 1000)));
  return path;
}

TEST(MapemTshark, DissectsTheSampleMapemAndSpatemAsSent) {
  P2CWS_REQUIRE_TSHARK();
  const std::string pcap = WriteMapSpatPcap();
  const auto rows = TsharkFields(pcap, {"btpb.dstport",
                                        "its.protocolVersion",
                                        "its.messageID",
                                        "its.stationID",
                                        "dsrc.msgIssueRevision",
                                        "dsrc.name",
                                        "dsrc.id",
                                        "dsrc.revision",
                                        "dsrc.lat",
                                        "dsrc.long",
                                        "dsrc.position3D.elevation",
                                        "dsrc.laneWidth",
                                        "dsrc.laneID",
                                        "dsrc.ingressApproach",
                                        "dsrc.egressApproach",
                                        "dsrc.laneType",
                                        "dsrc.x",
                                        "dsrc.y",
                                        "dsrc.dWidth",
                                        "dsrc.referenceLaneId",
                                        "dsrc.lane",
                                        "dsrc.signalGroup",
                                        "dsrc.moy",
                                        "dsrc.timeStamp",
                                        "dsrc.eventState",
                                        "dsrc.minEndTime",
                                        "dsrc.maxEndTime",
                                        "dsrc.likelyTime",
                                        "dsrc.movementName",
                                        "_ws.malformed",
                                        "_ws.expert"});
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("_ws.malformed"), "");
    EXPECT_EQ(r.at("_ws.expert"), "");
    EXPECT_EQ(r.at("its.protocolVersion"), "2");
    EXPECT_EQ(r.at("its.stationID"), "77");
  }
  const auto& m = rows[0];
  EXPECT_EQ(m.at("btpb.dstport"), "2003");
  EXPECT_EQ(m.at("its.messageID"), "5");  // mapem
  EXPECT_EQ(m.at("dsrc.msgIssueRevision"), "3");
  EXPECT_EQ(m.at("dsrc.name"), "Marienplatz test");
  EXPECT_EQ(m.at("dsrc.id"), "12");
  EXPECT_EQ(m.at("dsrc.revision"), "2");
  EXPECT_EQ(m.at("dsrc.lat"), "481371540");
  EXPECT_EQ(m.at("dsrc.long"), "115761240");
  EXPECT_EQ(m.at("dsrc.position3D.elevation"), "5200");
  EXPECT_EQ(m.at("dsrc.laneWidth"), "350");
  EXPECT_EQ(m.at("dsrc.laneID"), "1,2,3,4,5,6,7");
  EXPECT_EQ(m.at("dsrc.ingressApproach"), "1");
  EXPECT_EQ(m.at("dsrc.egressApproach"), "2,3");
  // LaneTypeAttributes alternative per lane: vehicle 0, crosswalk 1, bikeLane 2.
  EXPECT_EQ(m.at("dsrc.laneType"), "0,0,0,1,2,0,0");
  // Every node offset in cm, lane by lane (lane 6 is computed: no nodes).
  EXPECT_EQ(m.at("dsrc.x"), "-800,-7200,800,7200,175,0,-700,1400,-800,-3000,-175,0");
  EXPECT_EQ(m.at("dsrc.y"), "-175,0,-175,0,800,7200,1150,0,-400,0,-800,-7200");
  EXPECT_EQ(m.at("dsrc.dWidth"), "-50");
  EXPECT_EQ(m.at("dsrc.referenceLaneId"), "1");
  EXPECT_EQ(m.at("dsrc.lane"), "2,3,4,7");  // connectingLane.lane of every connection
  EXPECT_EQ(m.at("dsrc.signalGroup"), "1,2,3,4");
  const auto& s = rows[1];
  EXPECT_EQ(s.at("btpb.dstport"), "2004");
  EXPECT_EQ(s.at("its.messageID"), "4");  // spatem
  EXPECT_EQ(s.at("dsrc.id"), "12");
  EXPECT_EQ(s.at("dsrc.moy"), "457813");
  EXPECT_EQ(s.at("dsrc.signalGroup"), "1,2,3,4");
  EXPECT_EQ(s.at("dsrc.eventState"), "6,8,3,3,7");
  EXPECT_EQ(s.at("dsrc.minEndTime"), "8050,8300,8020");
  EXPECT_EQ(s.at("dsrc.maxEndTime"), "8120");
  EXPECT_EQ(s.at("dsrc.likelyTime"), "8075");
  EXPECT_EQ(s.at("dsrc.movementName"), "walk north");
}

TEST(MapemTshark, DissectsEveryOptionalComponentWithoutComplaint) {
  P2CWS_REQUIRE_TSHARK();
  const std::string path =
      std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out/mapem_spatem_coverage.pcap";
  GnConfig gn;
  {
    PcapWriter pcap(path);
    const int64_t t0 = testing::kTestEpochUs;
    pcap.Write(t0, WrapEthernet(gn, BuildShbBtpB(gn, {}, 1, kBtpPortMapem,
                                                 EncodeMapem(testing::EveryComponentMapem()),
                                                 kTrafficClassMapSpat, 1000)));
    pcap.Write(t0 + 1, WrapEthernet(gn, BuildShbBtpB(gn, {}, 1, kBtpPortSpatem,
                                                     EncodeSpatem(testing::EveryComponentSpatem()),
                                                     kTrafficClassMapSpat, 1000)));
  }
  const auto rows =
      TsharkFields(path, {"its.messageID", "dsrc.layerID", "dsrc.x", "dsrc.overlays",
                          "dsrc.userClass", "dsrc.rotateXY", "dsrc.scaleXaxis", "dsrc.scaleYaxis",
                          "dsrc.dElevation", "dsrc.enabledLanes", "dsrc.startTime", "dsrc.nextTime",
                          "dsrc.name", "_ws.malformed", "_ws.expert"});
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("_ws.malformed"), "");
    EXPECT_EQ(r.at("_ws.expert"), "");
  }
  EXPECT_EQ(rows[0].at("its.messageID"), "5");
  EXPECT_EQ(rows[0].at("dsrc.layerID"), "7");
  EXPECT_EQ(rows[0].at("dsrc.x").substr(0, 17), "-800,-7200,30000,");  // node-XY6 for 300 m
  EXPECT_EQ(rows[0].at("dsrc.userClass"), "4");
  EXPECT_EQ(rows[0].at("dsrc.scaleXaxis"), "-2048");
  EXPECT_EQ(rows[0].at("dsrc.scaleYaxis"), "2047");
  EXPECT_EQ(rows[0].at("dsrc.dElevation"), "-3");
  EXPECT_EQ(rows[1].at("its.messageID"), "4");
  EXPECT_EQ(rows[1].at("dsrc.startTime"), "0,0");
  EXPECT_EQ(rows[1].at("dsrc.nextTime"), "36001,36001");
}

// The regional extensions, advisory speed and maneuver assist our decoder skips are where the
// hand-made layout says: tshark finds them there, and the rest of the message as before.
TEST(MapemTshark, DissectsTheHandMadeSpatemWithExtras) {
  P2CWS_REQUIRE_TSHARK();
  const std::string path = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out/spatem_extras.pcap";
  GnConfig gn;
  {
    PcapWriter pcap(path);
    pcap.Write(testing::kTestEpochUs, WrapEthernet(gn, BuildShbBtpB(gn, {}, 1, kBtpPortSpatem,
                                                                    testing::SpatemWithExtrasPdu(),
                                                                    kTrafficClassMapSpat, 1000)));
  }
  const auto rows =
      TsharkFields(path, {"its.messageID", "dsrc.id", "dsrc.signalGroup", "dsrc.eventState",
                          "dsrc.minEndTime", "dsrc.likelyTime", "dsrc.regionId", "dsrc.type",
                          "dsrc.speed", "dsrc.connectionID", "dsrc.queueLength", "_ws.malformed"});
  ASSERT_EQ(rows.size(), 1u);
  const auto& r = rows[0];
  EXPECT_EQ(r.at("_ws.malformed"), "");
  EXPECT_EQ(r.at("its.messageID"), "4");
  EXPECT_EQ(r.at("dsrc.id"), "12");
  EXPECT_EQ(r.at("dsrc.signalGroup"), "1");
  EXPECT_EQ(r.at("dsrc.eventState"), "6");
  EXPECT_EQ(r.at("dsrc.minEndTime"), "8050");
  EXPECT_EQ(r.at("dsrc.likelyTime"), "8075");
  EXPECT_EQ(r.at("dsrc.regionId"), "3,3");
  EXPECT_EQ(r.at("dsrc.type"), "1");
  EXPECT_EQ(r.at("dsrc.speed"), "139");
  EXPECT_EQ(r.at("dsrc.connectionID"), "9");
  EXPECT_EQ(r.at("dsrc.queueLength"), "250");
}

}  // namespace
}  // namespace p2cws::v2x
