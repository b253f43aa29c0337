// CPM — Collective Perception Message as specified in ETSI TR 103 562 V2.1.1 (2019-12), the
// pre-standard CPM (ItsPduHeader protocolVersion 1, messageID 14; BTP-B port 2009) that
// Wireshark 4.0 — Debian 12's tshark — dissects as "its.message.cpm". The later TS 103 324
// V2.1.1 CPM (protocolVersion 2, information-object containers) is not dissected by tshark 4.0,
// so P2CWS sends the TR 103 562 form (docs/V2X.md).
//
// Modelled: management container (station type, segment info, reference position), the
// originating-RSU station data container, the sensor information container (radial, polygon and
// circular stationary detection areas) and the perceived object container with every component
// of PerceivedObject. Free-space addenda are not sent; the decoder refuses them (kUnsupported).
//
// Distances and speeds of perceived objects are relative to the reference position; for an
// originating RSU the frame is the local east-north plane there (x east, y north).
//
//   Cpm cpm;  cpm.header.station_id = 77;  cpm.reference_position = ...;
//   CpmPerceivedObject o;  o.object_id = 3;  o.x_distance.value = 1250;   // cm east
//   cpm.perceived_objects.push_back(o);  cpm.number_of_perceived_objects = 1;
//   std::vector<uint8_t> pdu = EncodeCpm(cpm);
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "v2x/its_container.h"

namespace p2cws::v2x {

constexpr int kDistanceConfidenceUnavailable = 102;  // DistanceConfidence (0..102)
constexpr int kObjectConfidenceUnavailable = 101;    // ObjectConfidence (0..101)
constexpr int kAngleValueUnavailable = 3601;         // WGS84AngleValue / CartesianAngleValue
constexpr int kAngleConfidenceUnavailable = 127;     // AngleConfidence (1..127)
constexpr int kSpeedExtendedUnavailable = 16383;     // SpeedValueExtended (-16383..16383)
constexpr int kSensorTypeMonoVideo = 3;              // SensorType monovideo
constexpr size_t kCpmMaxObjects = 128;               // PerceivedObjectContainer SIZE(1..128, ...)
constexpr size_t kCpmMaxSensors = 128;

// OffsetPoint: NodeOffsetPointXY (DSRC, the six X/Y alternatives; cm) and an optional
// NodeOffsetPointZ. The encoder picks the smallest alternative that holds the offsets.
struct OffsetPoint {
  int x_cm = 0;
  int y_cm = 0;
  std::optional<int> z_cm;
};

struct DetectionArea {
  enum Kind { kRadial = 1, kPolygon = 2, kCircular = 3 };  // DetectionArea CHOICE index
  Kind kind = kRadial;
  // stationarySensorRadial (AreaRadial).
  int range = 0;                   // Range (0..10000), 0.1 m
  int horizontal_angle_start = 0;  // WGS84AngleValue (0..3601), 0.1 deg from north, clockwise
  int horizontal_angle_end = 0;
  std::optional<int> vertical_angle_start;  // CartesianAngleValue (0..3601), 0.1 deg
  std::optional<int> vertical_angle_end;
  std::optional<OffsetPoint> sensor_position_offset;
  std::optional<int> sensor_height;  // SensorHeight (-5000..5000), cm
  // stationarySensorPolygon (PolyPointList SIZE(3..16, ...)).
  std::vector<OffsetPoint> polygon;
  // stationarySensorCircular (AreaCircular).
  std::optional<OffsetPoint> center;
  int radius = 0;  // Radius (0..10000), 0.1 m
};

struct SensorInformation {
  int sensor_id = 0;                // Identifier (0..255)
  int type = kSensorTypeMonoVideo;  // SensorType (0..15)
  DetectionArea detection_area;
  std::optional<int> free_space_confidence;  // FreeSpaceConfidence (0..101)
};

struct ObjectDistance {
  int value = 0;                                    // DistanceValue (-132768..132767), cm
  int confidence = kDistanceConfidenceUnavailable;  // DistanceConfidence (0..102), cm
};
struct SpeedExtended {
  int value = kSpeedExtendedUnavailable;         // SpeedValueExtended (-16383..16383), cm/s
  int confidence = kSpeedConfidenceUnavailable;  // SpeedConfidence (1..127), cm/s
};
struct ObjectDimension {
  int value = 0;                                    // ObjectDimensionValue (0..1023), 0.1 m
  int confidence = kDistanceConfidenceUnavailable;  // ObjectDimensionConfidence (0..102), cm
};
struct CartesianAngle {
  int value = kAngleValueUnavailable;            // CartesianAngleValue (0..3601), 0.1 deg
  int confidence = kAngleConfidenceUnavailable;  // AngleConfidence (1..127)
};

// ObjectClass: confidence and the class CHOICE {vehicle, person, animal, other}, each a subclass
// SEQUENCE {type DEFAULT 0, confidence DEFAULT 0}.
struct ObjectClass {
  enum Kind { kVehicle = 0, kPerson = 1, kAnimal = 2, kOther = 3 };
  int confidence = 0;  // ClassConfidence (0..101)
  Kind kind = kPerson;
  int subclass_type = 0;        // VehicleSubclassType / PersonSubclassType / ... (0..255)
  int subclass_confidence = 0;  // ClassConfidence (0..101)
};
constexpr int kPersonSubclassPedestrian = 1;     // PersonSubclassType pedestrian
constexpr int kPersonSubclassCyclist = 3;        // PersonSubclassType cyclist
constexpr int kVehicleSubclassPassengerCar = 3;  // VehicleSubclassType passengerCar (TR 103 562)

struct MatchedPosition {
  std::optional<int> lane_id;                       // LaneID (0..255)
  std::optional<int> longitudinal_lane_position;    // (0..32767), 0.1 m
  int longitudinal_lane_position_confidence = 102;  // (0..102)
};

struct CpmPerceivedObject {
  int object_id = 0;                 // Identifier (0..255)
  std::vector<int> sensor_id_list;   // SIZE(1..128, ...); empty = absent
  int time_of_measurement_ms = 0;    // TimeOfMeasurement (-1500..1500), ms before the reference
  std::optional<int> object_age_ms;  // ObjectAge (0..1500)
  int object_confidence = 0;         // ObjectConfidence (0..101), DEFAULT 0
  ObjectDistance x_distance, y_distance;
  std::optional<ObjectDistance> z_distance;
  SpeedExtended x_speed, y_speed;
  std::optional<SpeedExtended> z_speed;
  std::optional<Acceleration> x_acceleration, y_acceleration, z_acceleration;
  std::optional<CartesianAngle> yaw_angle;
  std::optional<ObjectDimension> planar_object_dimension1, planar_object_dimension2;
  std::optional<ObjectDimension> vertical_object_dimension;
  int object_ref_point = 0;                 // ObjectRefPoint (0..8), DEFAULT 0 (mid)
  std::optional<int> dynamic_status;        // DynamicStatus (0..2)
  std::vector<ObjectClass> classification;  // SIZE(1..8); empty = absent
  std::optional<MatchedPosition> matched_position;
};

struct Cpm {
  ItsPduHeader header{1, kMessageIdCpm, 0};
  uint16_t generation_delta_time = 0;  // TimestampIts mod 65536
  // CpmManagementContainer.
  int station_type = kStationRoadSideUnit;
  std::optional<int> total_segments;  // PerceivedObjectContainerSegmentInfo (1..127)
  std::optional<int> this_segment;    //   both set or both absent
  ReferencePosition reference_position;
  // StationDataContainer: originatingRSUContainer with an IntersectionReferenceID.
  std::optional<int> intersection_id;                 // IntersectionID (0..65535)
  std::optional<int> intersection_region;             // RoadRegulatorID (0..65535)
  std::vector<SensorInformation> sensors;             // SIZE(1..128, ...); empty = absent
  std::vector<CpmPerceivedObject> perceived_objects;  // SIZE(1..128, ...); empty = absent
  int number_of_perceived_objects = 0;                // NumberOfPerceivedObjects (0..255)
};

std::vector<uint8_t> EncodeCpm(const Cpm& cpm);
Cpm DecodeCpm(const uint8_t* data, size_t size);

}  // namespace p2cws::v2x
