// Encode -> decode -> equal, on edge values: the largest TimestampIts, "unavailable" sentinels,
// constraint bounds, empty and maximum-size lists, every optional component and CHOICE
// alternative. Equality is checked field by field and by re-encoding to identical bytes.
#include <gtest/gtest.h>

#include "v2x/cam.h"
#include "v2x/cpm.h"
#include "v2x/denm.h"
#include "v2x/its_time.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using testing::KitchenSinkCam;
using testing::kTestEpochUs;
using testing::PassengerCarCam;

void ExpectSamePosition(const ReferencePosition& a, const ReferencePosition& b) {
  EXPECT_EQ(a.latitude, b.latitude);
  EXPECT_EQ(a.longitude, b.longitude);
  EXPECT_EQ(a.semi_major_confidence, b.semi_major_confidence);
  EXPECT_EQ(a.semi_minor_confidence, b.semi_minor_confidence);
  EXPECT_EQ(a.semi_major_orientation, b.semi_major_orientation);
  EXPECT_EQ(a.altitude, b.altitude);
  EXPECT_EQ(a.altitude_confidence, b.altitude_confidence);
}

Cam RoundTrip(const Cam& cam) {
  const std::vector<uint8_t> pdu = EncodeCam(cam);
  Cam back = DecodeCam(pdu.data(), pdu.size());
  EXPECT_EQ(EncodeCam(back), pdu);
  return back;
}

TEST(CamRoundTrip, KitchenSink) {
  const Cam cam = KitchenSinkCam(kTestEpochUs);
  const Cam b = RoundTrip(cam);
  EXPECT_EQ(b.header.station_id, 555u);
  EXPECT_EQ(b.generation_delta_time, cam.generation_delta_time);
  ExpectSamePosition(b.reference_position, cam.reference_position);
  ASSERT_TRUE(b.vehicle_hf.has_value());
  const auto& hf = *b.vehicle_hf;
  EXPECT_EQ(hf.heading.value, 900);
  EXPECT_EQ(hf.speed.value, 1389);
  EXPECT_EQ(hf.curvature.value, -250);
  EXPECT_EQ(hf.yaw_rate.value, -100);
  EXPECT_EQ(*hf.acceleration_control, 0x41);
  EXPECT_EQ(*hf.lane_position, 2);
  EXPECT_EQ(hf.steering_wheel_angle->value, -10);
  EXPECT_EQ(hf.lateral_acceleration->value, 3);
  EXPECT_EQ(hf.vertical_acceleration->value, -2);
  EXPECT_EQ(*hf.performance_class, 1);
  EXPECT_EQ(*hf.cen_dsrc_tolling_zone->zone_id, 77u);
  ASSERT_TRUE(b.low_frequency.has_value());
  EXPECT_EQ(b.low_frequency->vehicle_role, 6);
  EXPECT_EQ(b.low_frequency->exterior_lights, 0x81);
  ASSERT_EQ(b.low_frequency->path_history.size(), 2u);
  EXPECT_EQ(b.low_frequency->path_history[0].delta_longitude, -200);
  EXPECT_EQ(b.low_frequency->path_history[0].path_delta_time, 5);
  EXPECT_EQ(b.low_frequency->path_history[1].delta_latitude, kDeltaLatLonUnavailable);
  EXPECT_EQ(b.low_frequency->path_history[1].path_delta_time, 0);
  ASSERT_TRUE(b.special_vehicle.has_value());
  EXPECT_EQ(b.special_vehicle->kind, SpecialVehicleContainer::kEmergency);
  EXPECT_EQ(b.special_vehicle->incident_indication->cause, 97);
  EXPECT_EQ(*b.special_vehicle->emergency_priority, 2);
}

TEST(CamRoundTrip, UnavailableSentinelsAndBounds) {
  Cam cam = PassengerCarCam(4294967295u, kTestEpochUs, kLatitudeUnavailable, kLongitudeUnavailable,
                            kSpeedValueUnavailable, kHeadingValueUnavailable);
  cam.header.protocol_version = 255;
  cam.generation_delta_time = 65535;
  cam.station_type = 255;
  cam.reference_position = ReferencePosition{};  // every field "unavailable"
  auto& hf = *cam.vehicle_hf;
  hf.heading.confidence = kHeadingConfidenceUnavailable;
  hf.speed.confidence = kSpeedConfidenceUnavailable;
  hf.drive_direction = 2;
  hf.vehicle_length = {1023, 4};
  hf.vehicle_width = 62;
  hf.longitudinal_acceleration = {kAccelerationUnavailable, kAccelerationConfidenceUnavailable};
  hf.curvature = {-1023, 7};
  hf.yaw_rate = {-32766, 8};
  hf.lane_position = -1;
  hf.performance_class = 7;
  const Cam b = RoundTrip(cam);
  EXPECT_EQ(b.header.station_id, 4294967295u);
  EXPECT_EQ(b.header.protocol_version, 255);
  EXPECT_EQ(b.generation_delta_time, 65535);
  EXPECT_EQ(b.station_type, 255);
  ExpectSamePosition(b.reference_position, ReferencePosition{});
  EXPECT_EQ(b.vehicle_hf->speed.value, kSpeedValueUnavailable);
  EXPECT_EQ(b.vehicle_hf->heading.value, kHeadingValueUnavailable);
  EXPECT_EQ(b.vehicle_hf->curvature.value, -1023);
  EXPECT_EQ(b.vehicle_hf->yaw_rate.value, -32766);
  EXPECT_EQ(*b.vehicle_hf->lane_position, -1);
  // The other ends of the ranges.
  cam.reference_position.latitude = -900000000;
  cam.reference_position.longitude = -1800000000;
  cam.reference_position.altitude = -100000;
  hf.curvature.value = 1023;
  hf.yaw_rate.value = 32767;
  const Cam c = RoundTrip(cam);
  EXPECT_EQ(c.reference_position.latitude, -900000000);
  EXPECT_EQ(c.reference_position.longitude, -1800000000);
  EXPECT_EQ(c.reference_position.altitude, -100000);
}

TEST(CamRoundTrip, MaximumPathHistoryAndEveryCurvatureModeForm) {
  Cam cam = KitchenSinkCam(kTestEpochUs);
  cam.low_frequency->path_history.clear();
  for (size_t i = 0; i < kPathHistoryMax; ++i) {
    cam.low_frequency->path_history.push_back(
        PathPoint{static_cast<int>(i) - 131071, 131072 - static_cast<int>(i), -12700, 65535});
  }
  cam.vehicle_hf->curvature_calculation_mode = -1;  // the first extension value
  const Cam b = RoundTrip(cam);
  ASSERT_EQ(b.low_frequency->path_history.size(), 40u);
  EXPECT_EQ(b.low_frequency->path_history[39].delta_latitude, 39 - 131071);
  EXPECT_EQ(b.vehicle_hf->curvature_calculation_mode, -1);
  cam.low_frequency->path_history.push_back(PathPoint{});
  EXPECT_THROW(EncodeCam(cam), core::Error);  // 41 points: outside SIZE(0..40)
}

TEST(CamRoundTrip, EverySpecialVehicleAlternative) {
  for (int kind = 0; kind <= 6; ++kind) {
    Cam cam = PassengerCarCam(9, kTestEpochUs, 481372000, 115762000, 500, 100);
    SpecialVehicleContainer s;
    s.kind = static_cast<SpecialVehicleContainer::Kind>(kind);
    s.embarkation_status = true;
    s.pt_activation_type = 2;
    s.pt_activation_data = std::vector<uint8_t>(20, 0xA5);
    s.special_transport_type = 0x9;
    s.light_bar_siren_in_use = 2;
    s.dangerous_goods_basic = 19;
    s.roadworks_sub_cause_code = 6;
    ClosedLanes lanes;
    lanes.inner_hard_shoulder_status = 2;
    lanes.driving_lane_status = std::vector<bool>(13, true);
    s.closed_lanes = lanes;
    s.incident_indication = CauseCode{94, 2};
    s.emergency_priority = 1;
    s.traffic_rule = 3;
    s.speed_limit_kmh = 255;
    cam.special_vehicle = s;
    const Cam b = RoundTrip(cam);
    ASSERT_TRUE(b.special_vehicle.has_value()) << kind;
    EXPECT_EQ(b.special_vehicle->kind, s.kind);
    EXPECT_EQ(b.special_vehicle->light_bar_siren_in_use,
              s.kind == SpecialVehicleContainer::kPublicTransport ||
                      s.kind == SpecialVehicleContainer::kDangerousGoods
                  ? 0
                  : 2)
        << kind;
  }
}

TEST(CamRoundTrip, RsuHighFrequencyWithSixteenZones) {
  Cam cam = PassengerCarCam(9, kTestEpochUs, 481372000, 115762000, 0, 0);
  cam.vehicle_hf.reset();
  RsuContainerHighFrequency rsu;
  for (int i = 0; i < 16; ++i) {
    ProtectedCommunicationZone z;
    z.zone_type = i % 2;  // 1 = temporaryCenDsrcTolling, an extension value
    if (i % 3 == 0) z.expiry_time = kTimestampItsMax;
    z.latitude = 481000000 + i;
    z.longitude = 115000000 - i;
    if (i % 4 == 0) z.radius_m = i == 0 ? 300 : 255;  // 300: beyond the (1..255, ...) root
    if (i % 5 == 0) z.zone_id = 134217727;
    rsu.protected_zones.push_back(z);
  }
  cam.rsu_hf = rsu;
  const Cam b = RoundTrip(cam);
  ASSERT_TRUE(b.rsu_hf.has_value());
  ASSERT_EQ(b.rsu_hf->protected_zones.size(), 16u);
  EXPECT_EQ(b.rsu_hf->protected_zones[1].zone_type, 1);
  EXPECT_EQ(*b.rsu_hf->protected_zones[0].expiry_time, kTimestampItsMax);
  EXPECT_EQ(*b.rsu_hf->protected_zones[0].radius_m, 300);
  EXPECT_EQ(*b.rsu_hf->protected_zones[5].zone_id, 134217727u);
}

TEST(DenmRoundTrip, MaximumTimesHistoryAndTraces) {
  Denm d;
  d.header.station_id = 4294967295u;
  d.action_id = {4294967295u, 65535};
  d.detection_time = kTimestampItsMax;
  d.reference_time = kTimestampItsMax;
  d.termination = Termination::kNegation;
  d.event_position.latitude = 900000000;
  d.event_position.longitude = 1800000000;
  d.relevance_distance = 7;
  d.relevance_traffic_direction = 3;
  d.validity_duration_s = 86400;
  d.transmission_interval_ms = 10000;
  d.station_type = 255;
  SituationContainer s;
  s.information_quality = 7;
  s.event_type = {kCauseCollisionRisk, kSubCauseVulnerableRoadUser};
  s.linked_cause = CauseCode{255, 255};
  for (size_t i = 0; i < kEventHistoryMax; ++i) {
    s.event_history.push_back(EventPoint{-131071, 131072, 12800, i % 2 ? 0 : 65535, 7});
  }
  d.situation = s;
  LocationContainer l;
  l.event_speed = Speed{16382, 1};
  l.event_position_heading = Heading{3600, 1};
  l.traces.assign(kTracesMax, PathHistory(kPathHistoryMax, PathPoint{1, 2, 3, 4}));
  l.road_type = 3;
  d.location = l;
  const std::vector<uint8_t> pdu = EncodeDenm(d);
  const Denm b = DecodeDenm(pdu.data(), pdu.size());
  EXPECT_EQ(EncodeDenm(b), pdu);
  EXPECT_EQ(b.action_id.originating_station_id, 4294967295u);
  EXPECT_EQ(b.action_id.sequence_number, 65535);
  EXPECT_EQ(b.detection_time, kTimestampItsMax);
  EXPECT_EQ(b.reference_time, kTimestampItsMax);
  EXPECT_EQ(*b.termination, Termination::kNegation);
  EXPECT_EQ(b.validity_duration_s, 86400);
  EXPECT_EQ(*b.transmission_interval_ms, 10000);
  EXPECT_EQ(b.situation->event_history.size(), kEventHistoryMax);
  EXPECT_EQ(b.situation->event_history[0].event_delta_time, 65535);
  EXPECT_EQ(b.situation->linked_cause->sub_cause, 255);
  EXPECT_EQ(b.location->traces.size(), kTracesMax);
  EXPECT_EQ(b.location->traces[6].size(), kPathHistoryMax);
  EXPECT_EQ(*b.location->road_type, 3);
}

TEST(DenmRoundTrip, DefaultValidityIsOmittedAndRestored) {
  Denm d;
  d.validity_duration_s = kValidityDurationDefault_s;  // DEFAULT 600: not encoded
  Denm e = d;
  e.validity_duration_s = 599;
  const auto pd = EncodeDenm(d), pe = EncodeDenm(e);
  const Denm bd = DecodeDenm(pd.data(), pd.size());
  EXPECT_EQ(bd.validity_duration_s, 600);
  // 17 more bits for the explicit value.
  EXPECT_GT(pe.size(), pd.size());
}

CpmPerceivedObject FullObject(int id) {
  CpmPerceivedObject o;
  o.object_id = id;
  o.sensor_id_list = {0, 255};
  o.time_of_measurement_ms = id % 2 ? -1500 : 1500;
  o.object_age_ms = 1500;
  o.object_confidence = 101;
  o.x_distance = {-132768, 0};
  o.y_distance = {132767, 102};
  o.z_distance = ObjectDistance{-5, 101};
  o.x_speed = {-16383, 1};
  o.y_speed = {16383, 127};
  o.z_speed = SpeedExtended{0, 127};
  o.x_acceleration = Acceleration{-160, 0};
  o.y_acceleration = Acceleration{161, 102};
  o.z_acceleration = Acceleration{0, 50};
  o.yaw_angle = CartesianAngle{3601, 127};
  o.planar_object_dimension1 = ObjectDimension{1023, 102};
  o.planar_object_dimension2 = ObjectDimension{0, 0};
  o.vertical_object_dimension = ObjectDimension{17, 5};
  o.object_ref_point = 8;
  o.dynamic_status = 2;
  for (int k = 0; k < 8; ++k) {
    o.classification.push_back(
        ObjectClass{101, static_cast<ObjectClass::Kind>(k % 4), k == 0 ? 0 : 255, k * 10});
  }
  o.matched_position = MatchedPosition{255, 32767, 102};
  return o;
}

Cpm RoundTrip(const Cpm& c) {
  const std::vector<uint8_t> pdu = EncodeCpm(c);
  Cpm back = DecodeCpm(pdu.data(), pdu.size());
  EXPECT_EQ(EncodeCpm(back), pdu);
  return back;
}

TEST(CpmRoundTrip, EmptyObjectListIsAnAbsentContainer) {
  Cpm c;
  c.header.station_id = 77;
  c.number_of_perceived_objects = 0;
  const Cpm b = RoundTrip(c);
  EXPECT_TRUE(b.perceived_objects.empty());
  EXPECT_TRUE(b.sensors.empty());
  EXPECT_EQ(b.number_of_perceived_objects, 0);
  EXPECT_EQ(b.header.protocol_version, 1);
  EXPECT_EQ(b.header.message_id, kMessageIdCpm);
}

TEST(CpmRoundTrip, MaximumObjectListWithEveryComponent) {
  Cpm c;
  c.header.station_id = 77;
  c.generation_delta_time = 65535;
  c.total_segments = 127;
  c.this_segment = 127;
  c.intersection_id = 65535;
  c.intersection_region = 0;
  for (int i = 0; i < static_cast<int>(kCpmMaxObjects); ++i)
    c.perceived_objects.push_back(FullObject(i));
  c.number_of_perceived_objects = 255;
  const Cpm b = RoundTrip(c);
  ASSERT_EQ(b.perceived_objects.size(), kCpmMaxObjects);
  const CpmPerceivedObject& o = b.perceived_objects[127];
  EXPECT_EQ(o.object_id, 127);
  EXPECT_EQ(o.time_of_measurement_ms, -1500);
  EXPECT_EQ(o.x_distance.value, -132768);
  EXPECT_EQ(o.y_distance.value, 132767);
  EXPECT_EQ(o.x_speed.value, -16383);
  EXPECT_EQ(o.y_acceleration->value, 161);
  EXPECT_EQ(o.object_ref_point, 8);
  ASSERT_EQ(o.classification.size(), 8u);
  EXPECT_EQ(o.classification[3].kind, ObjectClass::kOther);
  EXPECT_EQ(o.classification[3].subclass_type, 255);
  EXPECT_EQ(o.classification[0].subclass_type, 0);  // DEFAULT 0: omitted and restored
  EXPECT_EQ(*o.matched_position->longitudinal_lane_position, 32767);
  EXPECT_EQ(*b.total_segments, 127);
  EXPECT_EQ(*b.intersection_id, 65535);
  EXPECT_EQ(*b.intersection_region, 0);
  EXPECT_EQ(b.number_of_perceived_objects, 255);
}

TEST(CpmRoundTrip, ListBeyondTheExtensibleRoot) {
  // SIZE(1..128, ...): 129 objects take the extension form of the length.
  Cpm c;
  for (int i = 0; i < 129; ++i) {
    CpmPerceivedObject o;
    o.object_id = i % 256;
    c.perceived_objects.push_back(o);
  }
  const Cpm b = RoundTrip(c);
  EXPECT_EQ(b.perceived_objects.size(), 129u);
}

TEST(CpmRoundTrip, EveryDetectionAreaForm) {
  Cpm c;
  SensorInformation radial;
  radial.sensor_id = 255;
  radial.type = 15;
  radial.detection_area.kind = DetectionArea::kRadial;
  radial.detection_area.range = 10000;
  radial.detection_area.horizontal_angle_start = 3601;
  radial.detection_area.horizontal_angle_end = 0;
  radial.detection_area.vertical_angle_start = 0;
  radial.detection_area.vertical_angle_end = 3601;
  radial.detection_area.sensor_position_offset = OffsetPoint{-32768, 32767, -512};
  radial.detection_area.sensor_height = -5000;
  radial.free_space_confidence = 101;
  SensorInformation polygon;
  polygon.detection_area.kind = DetectionArea::kPolygon;
  for (int i = 0; i < 16; ++i) {
    // Offsets of each size class, so every node-XY alternative appears.
    const int mag = 300 << (i % 6);
    polygon.detection_area.polygon.push_back(OffsetPoint{i % 2 ? -mag : mag, 5, std::nullopt});
  }
  SensorInformation circle;
  circle.detection_area.kind = DetectionArea::kCircular;
  circle.detection_area.center = OffsetPoint{1, -1, 20000};
  circle.detection_area.radius = 10000;
  c.sensors = {radial, polygon, circle};
  const Cpm b = RoundTrip(c);
  ASSERT_EQ(b.sensors.size(), 3u);
  EXPECT_EQ(b.sensors[0].detection_area.sensor_position_offset->x_cm, -32768);
  EXPECT_EQ(*b.sensors[0].detection_area.sensor_position_offset->z_cm, -512);
  EXPECT_EQ(*b.sensors[0].free_space_confidence, 101);
  ASSERT_EQ(b.sensors[1].detection_area.polygon.size(), 16u);
  EXPECT_EQ(b.sensors[1].detection_area.polygon[5].x_cm, -(300 << 5));
  EXPECT_EQ(*b.sensors[2].detection_area.center->z_cm, 20000);
  // A polygon with two points breaks SIZE(3..16, ...)'s lower bound: the encoder refuses.
  c.sensors[1].detection_area.polygon.resize(2);
  EXPECT_THROW(EncodeCpm(c), core::Error);
}

}  // namespace
}  // namespace p2cws::v2x
