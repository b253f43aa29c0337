// MAPEM / SPATEM codec (known answers derived by hand from the ASN.1, round trips, refusals),
// the SPATEM phase prediction (TimeMark arithmetic by hand), and `site from-mapem` (the written
// YAML parsed with yaml-cpp against coordinates computed by hand from the sample intersection in
// mapem_samples.h).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "mapem_samples.h"
#include "site/site.h"
#include "v2x/geonet.h"
#include "v2x/mapem_site.h"
#include "v2x/pcap.h"
#include "v2x/signal_phase.h"
#include "v2x/signal_receiver.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using testing::SampleIntersectionMapem;
using testing::SampleSpatem;

using testing::Pack;

// A SPATEM with one intersection and one movement, field by field (ETSI TS 103 301 SPATEM,
// ISO TS 19091 DSRC; constrained whole numbers as value - lb in ceil(log2(range)) bits, X.691
// 12.2.2; no alignment):
TEST(MapemKnownAnswer, MinimalSpatem) {
  Spatem s;
  s.header = {2, kMessageIdSpatem, 1};
  IntersectionState is;
  is.id.id = 12;
  is.revision = 1;
  MovementState m;
  m.signal_group = 1;
  TimeChangeDetails t;
  t.min_end_time = 8050;
  t.likely_time = 8075;
  m.events = {{MovementPhaseState::kProtectedMovementAllowed, t}};
  is.states = {m};
  s.spat.intersections = {is};
  const std::vector<uint8_t> expected = Pack({
      {2, 8},     {4, 8},
      {1, 32},               // ItsPduHeader: protocolVersion, messageID 4 (spatem), stationID
      {0, 1},                // SPAT extension bit
      {0, 3},                // presence: timeStamp, name, regional
      {0, 5},                // intersections SIZE(1..32): 1 -> 0 in 5 bits
      {0, 1},                // IntersectionState extension bit
      {0, 6},                // presence: name, moy, timeStamp, enabledLanes, assist, regional
      {0, 1},     {12, 16},  // id: region absent, IntersectionID 12
      {1, 7},                // revision MsgCount (0..127)
      {0, 16},               // status IntersectionStatusObject SIZE(16)
      {0, 8},                // states SIZE(1..255): 1 -> 0
      {0, 1},     {0, 3},    // MovementState extension bit; movementName, assist, regional
      {1, 8},                // signalGroup 1
      {0, 4},                // state-time-speed SIZE(1..16): 1 -> 0
      {0, 1},     {4, 3},    // MovementEvent extension bit; timing present (100)
      {6, 4},                // eventState protected-Movement-Allowed (0..9)
      {4, 5},                // TimeChangeDetails presence: start, max, likely, conf, next
      {8050, 16},            // minEndTime TimeMark (0..36001)
      {8075, 16},            // likelyTime
  });
  EXPECT_EQ(EncodeSpatem(s), expected);
  const Spatem d = DecodeSpatem(expected.data(), expected.size());
  ASSERT_EQ(d.spat.intersections.size(), 1u);
  EXPECT_EQ(d.spat.intersections[0].states[0].events[0].timing->likely_time, 8075);
}

// The same SPATEM as a European signal controller may send it: a regional extension (addGrpC,
// regionId 3) on the SPAT and on the MovementState, an advisory speed (greenwave, 139) and a
// maneuver assist entry. They are read and dropped: what remains is MinimalSpatem's message.
TEST(MapemKnownAnswer, SpatemWithRegionalExtensionsAdvisorySpeedAndAssistDecodes) {
  const std::vector<uint8_t> with_extras = testing::SpatemWithExtrasPdu();
  const Spatem d = DecodeSpatem(with_extras.data(), with_extras.size());
  Spatem plain;
  plain.header = {2, kMessageIdSpatem, 1};
  IntersectionState is;
  is.id.id = 12;
  is.revision = 1;
  MovementState m;
  m.signal_group = 1;
  TimeChangeDetails t;
  t.min_end_time = 8050;
  t.likely_time = 8075;
  m.events = {{MovementPhaseState::kProtectedMovementAllowed, t}};
  is.states = {m};
  plain.spat.intersections = {is};
  EXPECT_EQ(EncodeSpatem(d), EncodeSpatem(plain));
  // One octet short of the last open type: truncated, not misread.
  EXPECT_THROW(DecodeSpatem(with_extras.data(), with_extras.size() - 1), UperError);
}

// A MAPEM with one intersection, one lane of two nodes (node-XY1 then node-XY2).
TEST(MapemKnownAnswer, MinimalMapem) {
  Mapem m;
  m.header = {2, kMessageIdMapem, 1};
  IntersectionGeometry g;
  g.id.id = 1;
  g.ref_point = {0, 0, std::nullopt};
  g.lane_width_cm = 350;
  GenericLane l;
  l.lane_id = 1;
  l.attributes.directional_use = kLaneIngress;
  l.nodes = {testing::Xy(100, -50), testing::Xy(-1000, 0)};
  g.lanes = {l};
  m.map.intersections = {g};
  const std::vector<uint8_t> expected = Pack({
      {2, 8},
      {5, 8},
      {1, 32},    // ItsPduHeader, messageID 5 (mapem)
      {0, 1},     // MapData extension bit
      {0x10, 8},  // presence: timeStamp layerType layerID intersections(1) ...
      {0, 7},     // msgIssueRevision 0
      {0, 5},     // intersections SIZE(1..32): 1
      {0, 1},
      {0x08, 5},  // IntersectionGeometry ext; name, laneWidth(1), speed, preempt,
                  // reg
      {0, 1},
      {1, 16},  // id: no region, 1
      {0, 7},   // revision
      {0, 1},
      {0, 2},            // Position3D ext; elevation, regional absent
      {900000000, 31},   // lat 0 in (-900000000..900000001)
      {1800000000, 32},  // long 0 in (-1800000000..1800000001)
      {350, 15},         // laneWidth (0..32767)
      {0, 8},            // laneSet SIZE(1..255): 1
      {0, 1},
      {0, 7},   // GenericLane ext; seven optional components absent
      {1, 8},   // laneID
      {0, 1},   // LaneAttributes.regional absent
      {2, 2},   // directionalUse: ingressPath (bit 0) -> "10"
      {0, 10},  // sharedWith
      {0, 1},
      {0, 3},  // LaneTypeAttributes ext bit, vehicle (0 of 8)
      {0, 1},
      {0, 8},  // LaneAttributes-Vehicle SIZE(8, ...): root, 8 bits
      {0, 1},
      {0, 1},  // NodeListXY ext bit, nodes (0 of 2)
      {0, 6},  // NodeSetXY SIZE(2..63): 2 -> 0
      {0, 1},
      {0, 1},
      {0, 3},  // NodeXY ext, attributes absent, node-XY1
      {612, 10},
      {462, 10},  // x 100, y -50 in Offset-B10 (-512..511)
      {0, 1},
      {0, 1},
      {1, 3},  // NodeXY ext, attributes absent, node-XY2
      {24, 11},
      {1024, 11},  // x -1000, y 0 in Offset-B11 (-1024..1023)
  });
  EXPECT_EQ(EncodeMapem(m), expected);
  const Mapem d = DecodeMapem(expected.data(), expected.size());
  ASSERT_EQ(d.map.intersections.size(), 1u);
  EXPECT_EQ(d.map.intersections[0].lanes[0].nodes[1].x_cm, -1000);
}

TEST(Mapem, RoundTripsTheSampleIntersection) {
  const Mapem m = SampleIntersectionMapem();
  const std::vector<uint8_t> pdu = EncodeMapem(m);
  const Mapem d = DecodeMapem(pdu.data(), pdu.size());
  EXPECT_EQ(EncodeMapem(d), pdu);
  const IntersectionGeometry& g = d.map.intersections.at(0);
  EXPECT_EQ(*g.name, "Marienplatz test");
  EXPECT_EQ(g.id.id, 12);
  EXPECT_EQ(g.ref_point.latitude, 481371540);
  EXPECT_EQ(*g.ref_point.elevation_dm, 5200);
  EXPECT_EQ(*g.lane_width_cm, 350);
  ASSERT_EQ(g.lanes.size(), 7u);
  EXPECT_EQ(g.lanes[0].connects_to.size(), 2u);
  EXPECT_EQ(*g.lanes[0].connects_to[1].maneuver, kManeuverLeft);
  EXPECT_EQ(*g.lanes[0].connects_to[1].signal_group, 2);
  EXPECT_EQ(g.lanes[0].nodes[0].local_node, std::vector<int>{kNodeAttributeStopLine});
  EXPECT_EQ(g.lanes[3].attributes.type, LaneType::kCrosswalk);
  EXPECT_EQ(*g.lanes[3].nodes[0].d_width_cm, -50);
  ASSERT_TRUE(g.lanes[5].computed.has_value());
  EXPECT_EQ(g.lanes[5].computed->offset_y_cm, -350);
  EXPECT_EQ(*g.lanes[5].connects_to[0].connection_id, 9);
  EXPECT_EQ(g.lanes[6].nodes[1].y_cm, -7200);
}

TEST(Mapem, RoundTripsTheSampleSpatem) {
  const Spatem s = SampleSpatem();
  const std::vector<uint8_t> pdu = EncodeSpatem(s);
  const Spatem d = DecodeSpatem(pdu.data(), pdu.size());
  EXPECT_EQ(EncodeSpatem(d), pdu);
  const IntersectionState& is = d.spat.intersections.at(0);
  EXPECT_EQ(*is.moy, 457813);
  EXPECT_EQ(*is.time_stamp, 20000);
  ASSERT_EQ(is.states.size(), 4u);
  EXPECT_EQ(*is.states[2].movement_name, "walk north");
  EXPECT_EQ(is.states[0].events.size(), 2u);
  EXPECT_EQ(*is.states[0].events[0].timing->max_end_time, 8120);
  EXPECT_EQ(*is.states[0].events[0].timing->confidence, 12);
}

TEST(Mapem, EveryTruncationIsRefusedAsTruncated) {
  for (const std::vector<uint8_t>& pdu :
       {EncodeMapem(SampleIntersectionMapem()), EncodeSpatem(SampleSpatem())}) {
    const bool map = pdu[1] == kMessageIdMapem;
    for (size_t n = 0; n + 1 < pdu.size(); ++n) {
      try {
        if (map) {
          DecodeMapem(pdu.data(), n);
        } else {
          DecodeSpatem(pdu.data(), n);
        }
        ADD_FAILURE() << "prefix of " << n << " octets decoded";
      } catch (const UperError& e) {
        EXPECT_EQ(e.failure(), UperFailure::kTruncated) << n << ": " << e.what();
      }
    }
  }
}

TEST(Mapem, RefusesOtherMessagesAndUnmodelledForms) {
  const std::vector<uint8_t> spat = EncodeSpatem(SampleSpatem());
  try {
    DecodeMapem(spat.data(), spat.size());
    FAIL() << "a SPATEM decoded as a MAPEM";
  } catch (const UperError& e) {
    EXPECT_EQ(e.failure(), UperFailure::kConstraint);
    EXPECT_NE(std::string(e.what()).find("messageID 4"), std::string::npos) << e.what();
  }
  // MapData with the roadSegments presence bit set (bit 48 + 1 + 4 = bit 53).
  std::vector<uint8_t> map = EncodeMapem(SampleIntersectionMapem());
  map[6] |= 0x80 >> 5;
  try {
    DecodeMapem(map.data(), map.size());
    FAIL() << "roadSegments accepted";
  } catch (const UperError& e) {
    EXPECT_EQ(e.failure(), UperFailure::kUnsupported) << e.what();
    EXPECT_NE(std::string(e.what()).find("roadSegments"), std::string::npos) << e.what();
  }
  // An eventState of 10 (MovementPhaseState has ten values and no extension marker).
  std::vector<uint8_t> bad = Pack({{2, 8},
                                   {4, 8},
                                   {1, 32},
                                   {0, 4},
                                   {0, 5},
                                   {0, 7},
                                   {0, 1},
                                   {12, 16},
                                   {1, 7},
                                   {0, 16},
                                   {0, 8},
                                   {0, 4},
                                   {1, 8},
                                   {0, 4},
                                   {0, 4},
                                   {10, 4}});
  try {
    DecodeSpatem(bad.data(), bad.size());
    FAIL() << "eventState 10 accepted";
  } catch (const UperError& e) {
    EXPECT_EQ(e.failure(), UperFailure::kConstraint) << e.what();
  }
  // Trailing octets.
  std::vector<uint8_t> longer = EncodeSpatem(SampleSpatem());
  longer.push_back(0);
  EXPECT_THROW(DecodeSpatem(longer.data(), longer.size()), UperError);
}

TEST(Mapem, EncoderRefusesValuesOutsideTheirConstraints) {
  Mapem m = SampleIntersectionMapem();
  m.map.intersections[0].lanes[0].nodes[1].x_cm = 40000;  // beyond Offset-B16
  EXPECT_THROW(EncodeMapem(m), core::Error);
  m = SampleIntersectionMapem();
  m.map.intersections[0].lanes[0].nodes.resize(1);  // NodeSetXY needs 2
  EXPECT_THROW(EncodeMapem(m), core::Error);
  Spatem s = SampleSpatem();
  s.spat.intersections[0].states[0].events[0].timing->min_end_time = 36002;
  EXPECT_THROW(EncodeSpatem(s), core::Error);
}

// ---- phase prediction ---------------------------------------------------------------------------

TEST(SignalPhase, TimeMarksWrapAtTheHour) {
  const int64_t hour_us = 3600LL * 1000000;
  const int64_t base = 1700000000LL * 1000000 / hour_us * hour_us;  // a full hour
  // 59:50 into the hour, mark 00:10 of the next: +20 s.
  EXPECT_DOUBLE_EQ(*SecondsUntilTimeMark(100, base + 3590LL * 1000000), 20.0);
  // 00:10, mark 59:50 of the previous hour: -20 s (already past).
  EXPECT_DOUBLE_EQ(*SecondsUntilTimeMark(35900, base + 10LL * 1000000), -20.0);
  // 13:20.25, mark 13:25.0: +4.75 s.
  EXPECT_DOUBLE_EQ(*SecondsUntilTimeMark(8050, base + 800250000), 4.75);
  EXPECT_DOUBLE_EQ(*SecondsUntilTimeMark(kTimeMarkLeapSecond, base + 3599LL * 1000000), 1.0);
  EXPECT_FALSE(SecondsUntilTimeMark(kTimeMarkUnknown, base).has_value());
  EXPECT_FALSE(SecondsUntilTimeMark(-1, base).has_value());
}

TEST(SignalPhase, PredictsEachGroupsStateAndEnd) {
  // kTestEpochUs is 22:13:20.000 UTC: TimeMark 8000. The caller's clock says 42.0 s then.
  const std::vector<SignalGroupState> g =
      PredictSignalPhases(SampleSpatem().spat, testing::kTestEpochUs, 42.0);
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].group, 1);
  EXPECT_EQ(g[0].intersection_id, 12);
  EXPECT_EQ(g[0].state, "green");
  EXPECT_EQ(g[0].phase, "protected-Movement-Allowed");
  EXPECT_TRUE(g[0].protected_movement);
  EXPECT_DOUBLE_EQ(g[0].t_s, 42.0);
  EXPECT_DOUBLE_EQ(*g[0].min_end_s, 47.0);     // 8050 - 8000 = 5 s
  EXPECT_DOUBLE_EQ(*g[0].likely_end_s, 49.5);  // 7.5 s
  EXPECT_DOUBLE_EQ(*g[0].max_end_s, 54.0);     // 12 s
  EXPECT_EQ(*g[0].next_state, "amber");
  EXPECT_EQ(g[1].state, "red");
  EXPECT_DOUBLE_EQ(*g[1].min_end_s, 72.0);
  EXPECT_FALSE(g[1].likely_end_s.has_value());
  EXPECT_FALSE(g[1].next_state.has_value());
  EXPECT_EQ(g[2].state, "red");
  EXPECT_FALSE(g[2].min_end_s.has_value());
  EXPECT_EQ(g[3].state, "amber");
  EXPECT_FALSE(g[3].protected_movement);
  EXPECT_DOUBLE_EQ(*g[3].min_end_s, 44.0);
}

TEST(SignalPhase, MapsEveryPhaseState) {
  const char* expected[] = {"unknown", "unknown", "red",   "red",   "red",
                            "green",   "green",   "amber", "amber", "amber"};
  for (int i = 0; i <= 9; ++i) {
    EXPECT_STREQ(SignalStateOf(static_cast<MovementPhaseState>(i)), expected[i]) << i;
  }
}

// ---- site from a MAPEM --------------------------------------------------------------------------

std::string OutDir() {
  std::string dir = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out/mapem";
  std::filesystem::create_directories(dir);
  return dir;
}

void WriteBytes(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::vector<std::vector<double>> Pts(const YAML::Node& n) {
  std::vector<std::vector<double>> out;
  for (const YAML::Node& p : n) out.push_back({p[0].as<double>(), p[1].as<double>()});
  return out;
}

void ExpectPoints(const YAML::Node& n, const std::vector<std::vector<double>>& want) {
  const auto got = Pts(n);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_NEAR(got[i][0], want[i][0], 0.0051) << "point " << i;
    EXPECT_NEAR(got[i][1], want[i][1], 0.0051) << "point " << i;
  }
}

YAML::Node LaneById(const YAML::Node& site, const std::string& id) {
  for (const YAML::Node& l : site["lanes"]) {
    if (l["id"].as<std::string>() == id) return l;
  }
  ADD_FAILURE() << "no lane " << id;
  return YAML::Node();
}

void CheckSampleSite(const YAML::Node& y) {
  EXPECT_EQ(y["name"].as<std::string>(), "Marienplatz test");
  EXPECT_NEAR(y["reference_position"]["lat_deg"].as<double>(), 48.137154, 1e-9);
  EXPECT_NEAR(y["reference_position"]["lon_deg"].as<double>(), 11.576124, 1e-9);
  EXPECT_NEAR(y["reference_position"]["alt_m"].as<double>(), 520.0, 1e-9);
  std::vector<std::string> ids;
  for (const YAML::Node& l : y["lanes"]) ids.push_back(l["id"].as<std::string>());
  EXPECT_EQ(ids, (std::vector<std::string>{"lane-1", "lane-1-straight-2", "lane-1-left-3", "lane-2",
                                           "lane-3", "lane-6", "lane-6-right-7", "lane-7"}));
  // Lane 1: nodes (-8, -1.75) and 72 m west of it, reversed into the driving direction.
  const YAML::Node l1 = LaneById(y, "lane-1");
  ExpectPoints(l1["centerline_m"], {{-80, -1.75}, {-8, -1.75}});
  EXPECT_DOUBLE_EQ(l1["width_m"].as<double>(), 3.5);
  EXPECT_EQ(l1["next"].as<std::vector<std::string>>(),
            (std::vector<std::string>{"lane-1-straight-2", "lane-1-left-3"}));
  EXPECT_EQ(l1["signal_group"].as<int>(), 1);  // groups differ: the straight connection's
  ExpectPoints(l1["stop_line_m"], {{-8, -3.5}, {-8, 0}});
  // Straight on: the stop line to lane 2's first node, parallel lanes -> one segment.
  const YAML::Node s = LaneById(y, "lane-1-straight-2");
  ExpectPoints(s["centerline_m"], {{-8, -1.75}, {8, -1.75}});
  EXPECT_EQ(s["next"].as<std::vector<std::string>>(), std::vector<std::string>{"lane-2"});
  EXPECT_EQ(s["signal_group"].as<int>(), 1);
  // Left: from (-8, -1.75) heading east to (1.75, 8) heading north; the tangents meet at
  // (1.75, -1.75). Bezier B(u) = (1-u)^2 A + 2u(1-u) C + u^2 B: B(0.5) = (-0.6875, 0.6875),
  // B(0.25) = 0.5625 A + 0.375 C + 0.0625 B = (-3.734375, -1.140625).
  const YAML::Node left = LaneById(y, "lane-1-left-3");
  const auto lp = Pts(left["centerline_m"]);
  ASSERT_EQ(lp.size(), 9u);
  EXPECT_NEAR(lp[0][0], -8, 0.0051);
  EXPECT_NEAR(lp[2][0], -3.734375, 0.0051);
  EXPECT_NEAR(lp[2][1], -1.140625, 0.0051);
  EXPECT_NEAR(lp[4][0], -0.6875, 0.0051);
  EXPECT_NEAR(lp[4][1], 0.6875, 0.0051);
  EXPECT_NEAR(lp[8][0], 1.75, 0.0051);
  EXPECT_NEAR(lp[8][1], 8, 0.0051);
  EXPECT_EQ(left["signal_group"].as<int>(), 2);
  EXPECT_EQ(left["next"].as<std::vector<std::string>>(), std::vector<std::string>{"lane-3"});
  // Egress lanes as sent, no stop line, no next.
  const YAML::Node l3 = LaneById(y, "lane-3");
  ExpectPoints(l3["centerline_m"], {{1.75, 8}, {1.75, 80}});
  EXPECT_FALSE(l3["stop_line_m"]);
  EXPECT_FALSE(l3["next"]);
  // Lane 6: lane 1 computed 3.5 m south; right turn (no maneuver bits) to lane 7 at (-1.75, -8)
  // heading south: tangents meet at (-1.75, -5.25); B(0.5) = (-3.3125, -5.9375).
  const YAML::Node l6 = LaneById(y, "lane-6");
  ExpectPoints(l6["centerline_m"], {{-80, -5.25}, {-8, -5.25}});
  ExpectPoints(l6["stop_line_m"], {{-8, -7}, {-8, -3.5}});
  EXPECT_EQ(l6["signal_group"].as<int>(), 4);
  const auto rp = Pts(LaneById(y, "lane-6-right-7")["centerline_m"]);
  ASSERT_EQ(rp.size(), 9u);
  EXPECT_NEAR(rp[4][0], -3.3125, 0.0051);
  EXPECT_NEAR(rp[4][1], -5.9375, 0.0051);
  // Crosswalk: centre-line (-7, 11.5) -> (7, 11.5), 3.5 - 0.5 = 3 m wide.
  ASSERT_EQ(y["crosswalks"].size(), 1u);
  const YAML::Node cw = y["crosswalks"][0];
  EXPECT_EQ(cw["id"].as<std::string>(), "crosswalk-4");
  ExpectPoints(cw["polygon_m"], {{-7, 13}, {7, 13}, {7, 10}, {-7, 10}});
  EXPECT_EQ(cw["signal_group"].as<int>(), 3);
}

TEST(SiteFromMapem, WritesLanesConnectorsStopLinesAndCrosswalksFromAUperFile) {
  const std::string in = OutDir() + "/sample.mapem";
  const std::string out = OutDir() + "/sample-site.yaml";
  WriteBytes(in, EncodeMapem(SampleIntersectionMapem()));
  const SiteFromMapem s = WriteSiteFromMapem(in, out, std::nullopt, std::make_pair(1280, 720));
  EXPECT_EQ(s.skipped_lanes, 1);  // the bike lane
  const YAML::Node y = YAML::LoadFile(out);
  EXPECT_FALSE(y["image_size_px"]);  // a map in metres: the camera is a commented template
  std::ifstream text(out);
  const std::string all((std::istreambuf_iterator<char>(text)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("#     image_size_px: [1280, 720]"), std::string::npos) << all;
  CheckSampleSite(y);
  // What it writes is a site file: a map (cameras to add) the site loader takes as it is, the
  // crosswalk's entrances at its two kerb ends.
  const site::Site loaded = site::LoadSite(out);
  EXPECT_TRUE(loaded.MultiCamera());
  EXPECT_TRUE(loaded.cameras.empty());
  ASSERT_EQ(loaded.crosswalks.size(), 1u);
  ASSERT_EQ(loaded.crosswalks[0].entrances_m.size(), 2u);
  EXPECT_EQ(loaded.crosswalks[0].entrances_m[0].p1_m, cv::Point2d(-7, 13));
  EXPECT_EQ(loaded.crosswalks[0].entrances_m[0].p2_m, cv::Point2d(-7, 10));
  EXPECT_EQ(loaded.crosswalks[0].entrances_m[1].p1_m, cv::Point2d(7, 13));
  EXPECT_EQ(loaded.crosswalks[0].entrances_m[1].p2_m, cv::Point2d(7, 10));
  EXPECT_EQ(loaded.crosswalks[0].signal_group, 3);
  EXPECT_EQ(loaded.lanes.size(), 8u);
}

TEST(SiteFromMapem, ReadsTheMapemFromOneGnBtpPacket) {
  const std::string in = OutDir() + "/sample-mapem.gn";
  const std::string out = OutDir() + "/sample-site-gn.yaml";
  const std::vector<uint8_t> map = EncodeMapem(SampleIntersectionMapem());
  WriteBytes(in, BuildShbBtpB(GnConfig{}, {}, 1, kBtpPortMapem, map, kTrafficClassMapSpat, 1000));
  WriteSiteFromMapem(in, out, std::nullopt, std::nullopt);
  CheckSampleSite(YAML::LoadFile(out));
  const std::string spat = OutDir() + "/sample-spatem.gn";
  WriteBytes(spat, BuildShbBtpB(GnConfig{}, {}, 1, kBtpPortSpatem, EncodeSpatem(SampleSpatem()),
                                kTrafficClassMapSpat, 1000));
  EXPECT_THROW(
      {
        try {
          WriteSiteFromMapem(spat, out, std::nullopt, std::nullopt);
        } catch (const core::Error& e) {
          EXPECT_NE(std::string(e.what()).find("sample-spatem.gn: a GeoNetworking packet to BTP "
                                               "port 2004, not a MAPEM (2003)"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      core::Error);
}

TEST(SiteFromMapem, ReadsTheMapemFromAPcapOfGnBtpPackets) {
  const std::string in = OutDir() + "/sample-mapem.pcap";
  const std::string out = OutDir() + "/sample-site-pcap.yaml";
  GnConfig gn;
  {
    PcapWriter pcap(in);
    // A SPATEM first (port 2004), then a corrupt packet to port 2003, then the MAPEM.
    const std::vector<uint8_t> spat = EncodeSpatem(SampleSpatem());
    pcap.Write(testing::kTestEpochUs,
               WrapEthernet(gn, BuildShbBtpB(gn, {}, 627084805000, kBtpPortSpatem, spat,
                                             kTrafficClassMapSpat, 1000)));
    pcap.Write(testing::kTestEpochUs + 1,
               WrapEthernet(gn, BuildShbBtpB(gn, {}, 627084805000, kBtpPortMapem, spat,
                                             kTrafficClassMapSpat, 1000)));
    pcap.Write(testing::kTestEpochUs + 2,
               WrapEthernet(gn, BuildShbBtpB(gn, {}, 627084805000, kBtpPortMapem,
                                             EncodeMapem(SampleIntersectionMapem()),
                                             kTrafficClassMapSpat, 1000)));
  }
  WriteSiteFromMapem(in, out, 12, std::nullopt);
  const YAML::Node y = YAML::LoadFile(out);
  EXPECT_FALSE(y["image_size_px"]);
  CheckSampleSite(y);
}

std::string ErrorOf(const std::string& path) {
  try {
    WriteSiteFromMapem(path, OutDir() + "/never.yaml", std::nullopt, std::nullopt);
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(SiteFromMapem, ErrorsNameTheFileAndTheDefect) {
  const std::string dir = OutDir();
  const std::vector<uint8_t> map = EncodeMapem(SampleIntersectionMapem());
  WriteBytes(dir + "/spat.bin", EncodeSpatem(SampleSpatem()));
  EXPECT_NE(ErrorOf(dir + "/spat.bin").find(dir + "/spat.bin: not a MAPEM"), std::string::npos)
      << ErrorOf(dir + "/spat.bin");
  WriteBytes(dir + "/short.bin", std::vector<uint8_t>(map.begin(), map.begin() + 40));
  EXPECT_NE(ErrorOf(dir + "/short.bin").find("short.bin: truncated MAPEM"), std::string::npos)
      << ErrorOf(dir + "/short.bin");
  Mapem empty;
  empty.header.station_id = 1;
  WriteBytes(dir + "/empty.bin", EncodeMapem(empty));
  EXPECT_NE(ErrorOf(dir + "/empty.bin").find("empty.bin: the MAPEM has no intersection"),
            std::string::npos)
      << ErrorOf(dir + "/empty.bin");
  Mapem dangling = SampleIntersectionMapem();
  dangling.map.intersections[0].lanes[0].connects_to[0].lane = 99;
  WriteBytes(dir + "/dangling.bin", EncodeMapem(dangling));
  EXPECT_NE(ErrorOf(dir + "/dangling.bin")
                .find("dangling.bin: intersection 12 lane 1 connectsTo[0]: lane 99 is not in "
                      "the laneSet"),
            std::string::npos)
      << ErrorOf(dir + "/dangling.bin");
  Mapem flat = SampleIntersectionMapem();
  flat.map.intersections[0].lanes[1].nodes[1] = testing::Xy(0, 0);  // on top of node 0
  WriteBytes(dir + "/flat.bin", EncodeMapem(flat));
  EXPECT_NE(ErrorOf(dir + "/flat.bin")
                .find("flat.bin: intersection 12 lane 2: two consecutive nodes coincide"),
            std::string::npos)
      << ErrorOf(dir + "/flat.bin");
  {
    PcapWriter pcap(dir + "/nomap.pcap");
    GnConfig gn;
    pcap.Write(testing::kTestEpochUs,
               WrapEthernet(gn, BuildShbBtpB(gn, {}, 1, kBtpPortSpatem,
                                             EncodeSpatem(SampleSpatem()), 2, 1000)));
  }
  EXPECT_NE(ErrorOf(dir + "/nomap.pcap").find("nomap.pcap: no MAPEM"), std::string::npos)
      << ErrorOf(dir + "/nomap.pcap");
  EXPECT_NE(ErrorOf(dir + "/missing.bin").find("missing.bin: cannot open"), std::string::npos);
  try {
    BuildSiteFromMapem(SampleIntersectionMapem(), "x.mapem", 13);
    ADD_FAILURE() << "intersection 13 found";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.mapem: no intersection 13"), std::string::npos);
  }
}

TEST(SiteFromMapem, TheCommandWritesTheSiteAndNamesTheFileOnError) {
  P2CWS_REQUIRE_BINARY();
  const std::string in = OutDir() + "/cli.mapem";
  const std::string out = OutDir() + "/cli-site.yaml";
  WriteBytes(in, EncodeMapem(SampleIntersectionMapem()));
  std::filesystem::remove(out);
  const auto r = p2cws::testing::RunP2cws(
      "site from-mapem --mapem " + in + " --out " + out + " --image-size 1920 1080", true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("intersection 12 (Marienplatz test): 8 lanes (3 connectors), 1 crosswalks, "
                       "1 other lanes skipped"),
            std::string::npos)
      << r.out;
  const YAML::Node y = YAML::LoadFile(out);
  EXPECT_TRUE(y["cameras"].IsSequence());
  CheckSampleSite(y);
  const std::string spat = OutDir() + "/cli-spat.bin";
  WriteBytes(spat, EncodeSpatem(SampleSpatem()));
  const auto bad =
      p2cws::testing::RunP2cws("site from-mapem --mapem " + spat + " --out " + out, true);
  EXPECT_EQ(bad.status, 2);  // a user error (docs/TESTING.md exit-code contract)
  EXPECT_NE(bad.out.find(spat + ": not a MAPEM"), std::string::npos) << bad.out;
}

// ---- receiving MAPEM / SPATEM -------------------------------------------------------------------

std::vector<uint8_t> Framed(uint16_t port, const std::vector<uint8_t>& pdu) {
  return BuildShbBtpB(GnConfig{}, {}, 627084805000, port, pdu, kTrafficClassMapSpat, 1000);
}

TEST(SignalReceiver, KeepsTheLatestStatePerGroupAndCountsEveryReject) {
  SignalReceiver rx;
  const int64_t now = testing::kTestEpochUs;  // the sample SPATEM's own moy + timeStamp
  const std::vector<uint8_t> map = EncodeMapem(SampleIntersectionMapem());
  const std::vector<uint8_t> spat = EncodeSpatem(SampleSpatem());
  EXPECT_EQ(
      rx.Receive(Framed(kBtpPortMapem, map).data(), Framed(kBtpPortMapem, map).size(), now, 10.0)
          .message_id,
      kMessageIdMapem);
  ASSERT_TRUE(rx.LatestMap().has_value());
  EXPECT_EQ(rx.LatestMap()->map.intersections[0].lanes.size(), 7u);
  const auto ok = Framed(kBtpPortSpatem, spat);
  EXPECT_EQ(rx.Receive(ok.data(), ok.size(), now + 300000, 10.3).reason, SignalRejectReason::kNone);
  std::vector<SignalGroupState> g = rx.Latest();
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].group, 1);
  EXPECT_EQ(g[0].state, "green");
  EXPECT_DOUBLE_EQ(*g[0].min_end_s, 10.3 + 4.7);  // TimeMark 8050 seen at 13:20.3
  // A later SPATEM: group 1 has turned amber; the others keep their states.
  Spatem later = SampleSpatem();
  later.spat.intersections[0].time_stamp = 25000;
  later.spat.intersections[0].states = {later.spat.intersections[0].states[0]};
  TimeChangeDetails amber_until;
  amber_until.min_end_time = 8280;
  later.spat.intersections[0].states[0].events = {
      {MovementPhaseState::kProtectedClearance, amber_until}};
  const auto l = Framed(kBtpPortSpatem, EncodeSpatem(later));
  EXPECT_EQ(rx.Receive(l.data(), l.size(), now + 5000000, 15.0).reason, SignalRejectReason::kNone);
  g = rx.Latest();
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].state, "amber");
  EXPECT_DOUBLE_EQ(*g[0].min_end_s, 38.0);  // seen at 13:25.0 = 8050: 8280 - 8050 = 23 s
  EXPECT_EQ(g[1].state, "red");
  // Rejects, each counted under its reason.
  const auto wrong_port = Framed(kBtpPortMapem, spat);
  EXPECT_EQ(rx.Receive(wrong_port.data(), wrong_port.size(), now, 0).reason,
            SignalRejectReason::kWrongMessageId);
  const auto cam_port = Framed(kBtpPortCam, spat);
  EXPECT_EQ(rx.Receive(cam_port.data(), cam_port.size(), now, 0).reason,
            SignalRejectReason::kNotSignalPort);
  std::vector<uint8_t> cut(spat.begin(), spat.end() - 3);
  const auto trunc = Framed(kBtpPortSpatem, cut);
  EXPECT_EQ(rx.Receive(trunc.data(), trunc.size(), now, 0).reason, SignalRejectReason::kTruncated);
  EXPECT_EQ(rx.Receive(ok.data(), ok.size() - 1, now, 0).reason, SignalRejectReason::kGnTruncated);
  EXPECT_EQ(rx.Receive(ok.data(), ok.size(), now + 2500000, 0).reason, SignalRejectReason::kStale);
  EXPECT_EQ(rx.Receive(ok.data(), ok.size(), now - 1000000, 0).reason, SignalRejectReason::kFuture);
  Spatem v1 = SampleSpatem();
  v1.header.protocol_version = 1;
  const auto old = Framed(kBtpPortSpatem, EncodeSpatem(v1));
  EXPECT_EQ(rx.Receive(old.data(), old.size(), now, 0).reason, SignalRejectReason::kWrongVersion);
  const std::vector<uint8_t> big(1500, 0);
  EXPECT_EQ(rx.Receive(big.data(), big.size(), now, 0).reason, SignalRejectReason::kOversized);
  const SignalReceiverStats& st = rx.stats();
  EXPECT_EQ(st.received, 11);
  EXPECT_EQ(st.mapem_accepted, 1);
  EXPECT_EQ(st.spatem_accepted, 2);
  EXPECT_EQ(st.rejected_total(), 8);
  EXPECT_EQ(st.rejected[static_cast<size_t>(SignalRejectReason::kStale)], 1);
  // The failed ones left the states alone.
  EXPECT_EQ(rx.Latest()[0].state, "amber");
}

TEST(SignalReceiver, SpatemFreshnessWrapsAtTheYear) {
  // 2024-01-01T00:00:00.5Z and a SPATEM stamped 2023-12-31T23:59:59.9 (moy 525599 of 2023,
  // a 365-day year = 525600 minutes; 59.9 s in the minute): 600 ms old, accepted.
  const int64_t now = 1704067200LL * 1000000 + 500000;
  Spatem s = SampleSpatem();
  s.spat.intersections[0].moy = 525599;
  s.spat.intersections[0].time_stamp = 59900;
  SignalReceiver rx;
  const auto p = Framed(kBtpPortSpatem, EncodeSpatem(s));
  EXPECT_EQ(rx.Receive(p.data(), p.size(), now, 0).reason, SignalRejectReason::kNone);
  SignalReceiverConfig strict;
  strict.max_age_ms = 500;
  SignalReceiver rx2(strict);
  EXPECT_EQ(rx2.Receive(p.data(), p.size(), now, 0).reason, SignalRejectReason::kStale);
}

}  // namespace
}  // namespace p2cws::v2x
