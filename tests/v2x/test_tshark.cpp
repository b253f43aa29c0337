// Interoperability with an implementation nobody here wrote: Wireshark 4.0's GeoNetworking,
// BTP and ETSI ITS dissectors (Debian package `tshark`) decode the pcap P2CWS writes for a
// crossing scenario, and the decoded values are what the scenario says — cause 97 / sub-cause
// 4, one actionID repeated then terminated, event position, validity, times, the CPM objects'
// count, ids, distances and speeds, and a CAM's fields. A second pcap exercises every optional
// component we encode and must dissect without a single malformed or expert-flagged packet.
//
// Without tshark the test skips with a message, unless P2CWS_REQUIRE_DATA=1 (CI), where it fails.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "common/tshark.h"
#include "v2x/transmitter.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using testing::KitchenSinkCam;
using testing::kTestEpochUs;
using testing::TestSiteOrigin;

constexpr int64_t kMs = 1000;

using p2cws::testing::TsharkFields;
#define REQUIRE_TSHARK() P2CWS_REQUIRE_TSHARK()

std::string OutDir() {
  std::string dir = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out";
  std::filesystem::create_directories(dir);
  return dir;
}

std::string WireLat(const cv::Point2d& p) {
  return std::to_string(
      std::lround(core::LocalTangentPlane(TestSiteOrigin()).ToGeo(p).lat_deg * 1e7));
}
std::string WireLon(const cv::Point2d& p) {
  return std::to_string(
      std::lround(core::LocalTangentPlane(TestSiteOrigin()).ToGeo(p).lon_deg * 1e7));
}

// The scenario: a pedestrian crossing northwards at x = 2 m, a second one standing, a car
// eastbound at 9 m/s on y = -1.5 m. The engine raises conflict 1 at 300 ms (warning), updates
// it every 100 ms, escalates to imminent at 850 ms and cancels at 1500 ms. Ticks every 50 ms
// for 2 s; every observation reaches the transmitter 40 ms after it was measured.
std::string WriteScenarioPcap() {
  V2xConfig cfg;
  cfg.station_id = 77;
  cfg.reference.site_origin = TestSiteOrigin();
  cfg.cpm.sensor.range_m = 60;
  cfg.cpm.sensor.heading_start_deg = 315;
  cfg.cpm.sensor.heading_end_deg = 45;
  V2xTransmitter tx(cfg);
  std::string path = OutDir() + "/scenario.pcap";
  V2xOutput out("", 0, path, cfg.gn);
  const int64_t t0 = kTestEpochUs;
  for (int64_t rel = 0; rel <= 2000; rel += 50) {
    const int64_t now = t0 + rel * kMs, meas = now - 40 * kMs;
    const double tm = (rel - 40) / 1000.0;
    std::vector<PerceivedObject> objs(3);
    objs[0].id = 100;
    objs[0].position_m = {2.0, -4.0 + 1.4 * tm};
    objs[0].velocity_mps = {0, 1.4};
    objs[1].id = 200;
    objs[1].position_m = {-6.0, 5.5};
    objs[2].id = 7;
    objs[2].object_class = PerceivedObject::Class::kVehicle;
    objs[2].position_m = {-40.0 + 9.0 * tm, -1.5};
    objs[2].velocity_mps = {9, 0};
    objs[2].length_m = 4.5;
    objs[2].width_m = 1.8;
    for (auto& o : objs) o.t_us = meas;
    std::vector<HazardEvent> ev;
    if (rel >= 300 && rel <= 1500 && rel % 50 == 0) {
      HazardEvent e;
      e.conflict_id = 1;
      e.t_us = meas;
      e.position_m = {2.0, -1.5};
      e.level = rel >= 850 ? HazardLevel::kImminent : HazardLevel::kWarning;
      e.kind = rel == 300    ? HazardEvent::Kind::kNew
               : rel == 1500 ? HazardEvent::Kind::kCancel
                             : HazardEvent::Kind::kUpdate;
      if (rel == 300 || rel % 100 == 0 || rel == 850 || rel == 1500) ev.push_back(e);
    }
    out.Deliver(tx.Tick(now, ClockStatus::kSynchronised, ev, objs));
  }
  return path;
}

TEST(Tshark, DecodesTheScenarioDenmsAsSent) {
  REQUIRE_TSHARK();
  const std::string pcap = WriteScenarioPcap();
  const auto rows = TsharkFields(
      pcap, {"frame.time_epoch", "btpb.dstport", "its.protocolVersion", "its.messageID",
             "its.stationID", "its.causeCode", "its.subCauseCode", "its.originatingStationID",
             "its.sequenceNumber", "denm.termination", "denm.validityDuration",
             "denm.transmissionInterval", "denm.stationType", "denm.detectionTime",
             "denm.referenceTime", "its.latitude", "its.longitude", "_ws.malformed", "_ws.expert"});
  std::vector<std::map<std::string, std::string>> denms;
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("_ws.malformed"), "");
    EXPECT_EQ(r.at("_ws.expert"), "");
    if (r.at("btpb.dstport") == "2002") denms.push_back(r);
  }
  // Sent at 300, 400, ..., 800 ms, at once on the escalation at 850, then 950 .. 1450 on the
  // new cadence; the cancellation at 1500 and repeated at 1600, 1700, 1800 ms.
  ASSERT_EQ(denms.size(), 17u);
  const int64_t its0 = 627084805000;  // TimestampIts of t0 = 2023-11-14T22:13:20Z
  const std::vector<int> sent_ms = {300,  400,  500,  600,  700,  800,  850,  950, 1050,
                                    1150, 1250, 1350, 1450, 1500, 1600, 1700, 1800};
  for (size_t i = 0; i < denms.size(); ++i) {
    const auto& d = denms[i];
    SCOPED_TRACE("DENM " + std::to_string(i));
    EXPECT_EQ(d.at("its.protocolVersion"), "2");
    EXPECT_EQ(d.at("its.messageID"), "1");
    EXPECT_EQ(d.at("its.stationID"), "77");
    EXPECT_EQ(d.at("its.originatingStationID"), "77");  // actionID: (77, 0) throughout
    EXPECT_EQ(d.at("its.sequenceNumber"), "0");
    EXPECT_EQ(d.at("denm.validityDuration"), "2");
    EXPECT_EQ(d.at("denm.transmissionInterval"), "100");
    EXPECT_EQ(d.at("denm.stationType"), "15");
    EXPECT_EQ(d.at("its.latitude"), WireLat({2.0, -1.5}));
    EXPECT_EQ(d.at("its.longitude"), WireLon({2.0, -1.5}));
    char epoch[32];
    std::snprintf(epoch, sizeof epoch, "%d.%03d000000", 1700000000 + sent_ms[i] / 1000,
                  sent_ms[i] % 1000);
    EXPECT_EQ(d.at("frame.time_epoch"), epoch);
    const bool termination = i >= 13;
    EXPECT_EQ(d.at("denm.termination"), termination ? "0" : "");  // isCancellation
    EXPECT_EQ(d.at("its.causeCode"), termination ? "" : "97");    // collisionRisk
    EXPECT_EQ(d.at("its.subCauseCode"), termination ? "" : "4");  // vulnerableRoadUser
  }
  // detectionTime = measurement of the event (tick - 40 ms), referenceTime = the tick that
  // applied it.
  EXPECT_EQ(denms[0].at("denm.detectionTime"), std::to_string(its0 + 260));
  EXPECT_EQ(denms[0].at("denm.referenceTime"), std::to_string(its0 + 300));
  EXPECT_EQ(denms[6].at("denm.referenceTime"), std::to_string(its0 + 850));
  EXPECT_EQ(denms[13].at("denm.detectionTime"), std::to_string(its0 + 1460));
  EXPECT_EQ(denms[16].at("denm.referenceTime"), std::to_string(its0 + 1500));
  // Sanity of the geodesy against a spherical estimate: 1.5 m south is ~ -134.9e-7 degrees.
  const double dlat = std::stod(denms[0].at("its.latitude")) - 481371540.0;
  EXPECT_NEAR(dlat, -1.5 / 111200.0 * 1e7, 1.0);
}

TEST(Tshark, DecodesTheScenarioCpmsAsSent) {
  REQUIRE_TSHARK();
  const std::string pcap = WriteScenarioPcap();
  const auto rows = TsharkFields(
      pcap,
      {"frame.time_epoch", "btpb.dstport", "its.protocolVersion", "its.messageID",
       "cpm.stationType", "cpm.generationDeltaTime", "cpm.numberOfPerceivedObjects",
       "cpm.perceivedObjectContainer", "cpm.objectID", "cpm.value", "cpm.timeOfMeasurement",
       "cpm.type", "cpm.sensorInformationContainer", "cpm.range", "its.latitude", "its.longitude"});
  std::vector<std::map<std::string, std::string>> cpms;
  for (const auto& r : rows) {
    if (r.at("btpb.dstport") == "2009") cpms.push_back(r);
  }
  ASSERT_EQ(cpms.size(), 21u);  // 10 Hz for 2 s, pedestrians present throughout
  int with_objects = 0, with_sensor = 0;
  for (size_t i = 0; i < cpms.size(); ++i) {
    const auto& c = cpms[i];
    SCOPED_TRACE("CPM " + std::to_string(i));
    EXPECT_EQ(c.at("its.protocolVersion"), "1");  // TR 103 562 CPM
    EXPECT_EQ(c.at("its.messageID"), "14");
    EXPECT_EQ(c.at("cpm.stationType"), "15");
    EXPECT_EQ(c.at("cpm.numberOfPerceivedObjects"), "3");
    EXPECT_EQ(c.at("its.latitude"), "481371540");  // reference position = site origin
    EXPECT_EQ(c.at("its.longitude"), "115761240");
    // generationDeltaTime = (627084805000 + 100 i) mod 65536.
    EXPECT_EQ(c.at("cpm.generationDeltaTime"), std::to_string((50056 + 100 * i) % 65536));
    if (!c.at("cpm.sensorInformationContainer").empty()) {
      ++with_sensor;
      EXPECT_EQ(c.at("cpm.range"), "600");  // 60 m in 0.1 m
    }
    if (c.at("cpm.perceivedObjectContainer").empty()) continue;
    ++with_objects;
    // Everyone at 0, 500, 1000, 1500, 2000 ms: the pedestrians every 500 ms, the car each
    // time it has moved more than 4 m (4.5 m per 500 ms).
    EXPECT_EQ(i % 5, 0u);
    EXPECT_EQ(c.at("cpm.perceivedObjectContainer"), "3");
    EXPECT_EQ(c.at("cpm.objectID"), "0,1,2");
    EXPECT_EQ(c.at("cpm.timeOfMeasurement"), "40,40,40");
  }
  EXPECT_EQ(with_objects, 5);
  EXPECT_EQ(with_sensor, 3);  // at 0, 1 and 2 s
  // The first CPM's objects in cm and cm/s relative to the RSU (x east, y north), measured at
  // -40 ms: the crosser at (2, -4 - 0.056), the stander at (-6, 5.5), the car at (-40.36, -1.5)
  // with its 4.5 x 1.8 m footprint; then the sensor type (3 monovideo) and the pedestrian
  // subclass (1) twice.
  EXPECT_EQ(cpms[0].at("cpm.value"), "200,-406,0,140,-600,550,0,0,-4036,-150,900,0,45,18");
  EXPECT_EQ(cpms[0].at("cpm.type"), "3,1,1");
}

// ExteriorLights' turn signals as Wireshark reads them (its.ExteriorLights.left/rightTurnSignalOn,
// its masks 0x20 / 0x10 of the octet), and our indicator of the same CAMs.
TEST(Tshark, ReadsTheTurnSignalsOfOurExteriorLights) {
  REQUIRE_TSHARK();
  const std::string path = OutDir() + "/exterior_lights.pcap";
  const int64_t t0 = kTestEpochUs;
  const uint8_t lights[] = {0x20, 0x10, 0x30, 0x88};
  {
    GnConfig gn;
    PcapWriter pcap(path);
    for (size_t i = 0; i < 4; ++i) {
      Cam cam = KitchenSinkCam(t0);
      cam.low_frequency->exterior_lights = lights[i];
      pcap.Write(t0 + static_cast<int64_t>(i), WrapEthernet(gn, testing::CamDatagram(cam, t0)));
    }
  }
  const auto rows = TsharkFields(
      path, {"its.ExteriorLights.leftTurnSignalOn", "its.ExteriorLights.rightTurnSignalOn",
             "its.ExteriorLights.lowBeamHeadlightsOn"});
  ASSERT_EQ(rows.size(), 4u);
  auto on = [](const std::string& v) { return v == "1" || v == "True"; };
  const core::Indicator want[] = {core::Indicator::kLeft, core::Indicator::kRight,
                                  core::Indicator::kNone, core::Indicator::kNone};
  for (size_t i = 0; i < 4; ++i) {
    const bool left = on(rows[i].at("its.ExteriorLights.leftTurnSignalOn"));
    const bool right = on(rows[i].at("its.ExteriorLights.rightTurnSignalOn"));
    EXPECT_EQ(left, (lights[i] & 0x20) != 0) << i;
    EXPECT_EQ(right, (lights[i] & 0x10) != 0) << i;
    EXPECT_EQ(on(rows[i].at("its.ExteriorLights.lowBeamHeadlightsOn")), i == 3) << i;
    // Wireshark's reading, mapped by the rule (one side alone), is our indicator.
    const core::Indicator theirs = left == right ? core::Indicator::kNone
                                   : left        ? core::Indicator::kLeft
                                                 : core::Indicator::kRight;
    EXPECT_EQ(theirs, want[i]) << i;
    EXPECT_EQ(IndicatorFromExteriorLights(lights[i]), want[i]) << i;
  }
}

TEST(Tshark, DecodesACamAndEveryOptionalComponentWithoutComplaint) {
  REQUIRE_TSHARK();
  const std::string path = OutDir() + "/coverage.pcap";
  const int64_t t0 = kTestEpochUs;
  GnConfig gn;
  {
    PcapWriter pcap(path);
    const Cam cam = KitchenSinkCam(t0);
    pcap.Write(t0, WrapEthernet(gn, testing::CamDatagram(cam, t0)));
    Cam rsu = KitchenSinkCam(t0);
    rsu.vehicle_hf.reset();
    rsu.low_frequency.reset();
    rsu.special_vehicle.reset();
    RsuContainerHighFrequency hf;
    ProtectedCommunicationZone z;
    z.zone_type = 1;
    z.expiry_time = 627084805000;
    z.latitude = 481000000;
    z.longitude = 115000000;
    z.radius_m = 50;
    z.zone_id = 4711;
    hf.protected_zones = {z, z};
    rsu.rsu_hf = hf;
    pcap.Write(t0 + 1, WrapEthernet(gn, testing::CamDatagram(rsu, t0)));
    for (int kind = 0; kind <= 6; ++kind) {
      Cam s = KitchenSinkCam(t0);
      s.special_vehicle->kind = static_cast<SpecialVehicleContainer::Kind>(kind);
      s.special_vehicle->pt_activation_type = 1;
      s.special_vehicle->pt_activation_data = {1, 2, 3};
      s.special_vehicle->roadworks_sub_cause_code = 3;
      ClosedLanes lanes;
      lanes.outer_hard_shoulder_status = 1;
      lanes.driving_lane_status = std::vector<bool>{true, false, true};
      s.special_vehicle->closed_lanes = lanes;
      s.special_vehicle->traffic_rule = 2;
      s.special_vehicle->speed_limit_kmh = 30;
      pcap.Write(t0 + 2 + kind, WrapEthernet(gn, testing::CamDatagram(s, t0)));
    }
    // A DENM with every optional component.
    Denm d;
    d.header.station_id = 77;
    d.action_id = {77, 9};
    d.detection_time = 627084805000;
    d.reference_time = 627084805100;
    d.event_position.latitude = 481371540;
    d.event_position.longitude = 115761240;
    d.relevance_distance = 1;
    d.relevance_traffic_direction = 2;
    d.validity_duration_s = 3;
    d.transmission_interval_ms = 100;
    SituationContainer sit;
    sit.information_quality = 5;
    sit.event_type = {97, 4};
    sit.linked_cause = CauseCode{12, 1};
    sit.event_history = {EventPoint{10, 20, 30, 40, 3}, EventPoint{1, 2, 3, 0, 4}};
    d.situation = sit;
    LocationContainer loc;
    loc.event_speed = Speed{140, 20};
    loc.event_position_heading = Heading{450, 10};
    loc.traces = {PathHistory{PathPoint{5, 6, 7, 8}}, PathHistory{}};
    loc.road_type = 0;
    d.location = loc;
    GnPositionVector pv;
    pcap.Write(t0 + 20, WrapEthernet(gn, BuildShbBtpB(gn, pv, 627084805100, kBtpPortDenm,
                                                      EncodeDenm(d), 0, 3000)));
    // A CPM with every detection area and an object with every component.
    Cpm c;
    c.header.station_id = 77;
    c.total_segments = 2;
    c.this_segment = 1;
    c.intersection_id = 12;
    c.intersection_region = 3;
    SensorInformation radial;
    radial.detection_area.range = 500;
    radial.detection_area.horizontal_angle_start = 3000;
    radial.detection_area.horizontal_angle_end = 600;
    radial.detection_area.vertical_angle_start = 100;
    radial.detection_area.vertical_angle_end = 200;
    radial.detection_area.sensor_position_offset = OffsetPoint{-3000, 1500, 600};
    radial.detection_area.sensor_height = 600;
    radial.free_space_confidence = 90;
    SensorInformation poly;
    poly.sensor_id = 1;
    poly.detection_area.kind = DetectionArea::kPolygon;
    poly.detection_area.polygon = {{0, 0, std::nullopt},
                                   {3000, 0, std::nullopt},
                                   {3000, 3000, std::nullopt},
                                   {20000, -20000, std::nullopt}};
    SensorInformation circ;
    circ.sensor_id = 2;
    circ.detection_area.kind = DetectionArea::kCircular;
    circ.detection_area.center = OffsetPoint{100, 100, std::nullopt};
    circ.detection_area.radius = 300;
    c.sensors = {radial, poly, circ};
    CpmPerceivedObject o;
    o.object_id = 9;
    o.sensor_id_list = {0, 1};
    o.time_of_measurement_ms = -20;
    o.object_age_ms = 700;
    o.object_confidence = 90;
    o.x_distance = {1234, 20};
    o.y_distance = {-567, 20};
    o.z_distance = ObjectDistance{100, 50};
    o.x_speed = {-140, 10};
    o.y_speed = {30, 10};
    o.z_speed = SpeedExtended{0, 10};
    o.x_acceleration = Acceleration{5, 10};
    o.y_acceleration = Acceleration{-5, 10};
    o.z_acceleration = Acceleration{0, 10};
    o.yaw_angle = CartesianAngle{900, 10};
    o.planar_object_dimension1 = ObjectDimension{5, 10};
    o.planar_object_dimension2 = ObjectDimension{5, 10};
    o.vertical_object_dimension = ObjectDimension{17, 10};
    o.object_ref_point = 4;
    o.dynamic_status = 0;
    o.classification = {ObjectClass{80, ObjectClass::kPerson, 1, 80},
                        ObjectClass{20, ObjectClass::kVehicle, 3, 20}};
    o.matched_position = MatchedPosition{2, 150, 20};
    c.perceived_objects = {o};
    c.number_of_perceived_objects = 1;
    pcap.Write(t0 + 30, WrapEthernet(gn, BuildShbBtpB(gn, pv, 627084805100, kBtpPortCpm,
                                                      EncodeCpm(c), 2, 1000)));
  }
  const auto rows = TsharkFields(
      path, {"frame.protocols", "its.messageID", "its.stationID", "its.speedValue",
             "its.headingValue", "cam.stationType", "cam.generationDeltaTime", "its.deltaLatitude",
             "its.sequenceNumber", "cpm.totalMsgSegments", "cpm.sensorHeight", "cpm.objectID",
             "cpm.class", "_ws.malformed", "_ws.expert"});
  ASSERT_EQ(rows.size(), 11u);
  for (const auto& r : rows) {
    EXPECT_NE(r.at("frame.protocols").find("gnw:btpb:its"), std::string::npos)
        << r.at("frame.protocols");
    EXPECT_EQ(r.at("_ws.malformed"), "");
    EXPECT_EQ(r.at("_ws.expert"), "");
  }
  // The kitchen-sink CAM.
  EXPECT_EQ(rows[0].at("its.messageID"), "2");
  EXPECT_EQ(rows[0].at("its.stationID"), "555");
  EXPECT_EQ(rows[0].at("its.speedValue"), "1389");
  EXPECT_EQ(rows[0].at("its.headingValue"), "900");
  EXPECT_EQ(rows[0].at("cam.stationType"), "5");
  EXPECT_EQ(rows[0].at("cam.generationDeltaTime"), "50056");
  EXPECT_EQ(rows[0].at("its.deltaLatitude"), "100,131072");
  EXPECT_EQ(rows[9].at("its.sequenceNumber"), "9");
  EXPECT_EQ(rows[10].at("cpm.totalMsgSegments"), "2");
  EXPECT_EQ(rows[10].at("cpm.sensorHeight"), "600");
  EXPECT_EQ(rows[10].at("cpm.objectID"), "9");
  EXPECT_EQ(rows[10].at("cpm.class"), "1,0");
}

}  // namespace
}  // namespace p2cws::v2x
