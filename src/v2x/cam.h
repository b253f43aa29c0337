// CAM — Cooperative Awareness Message, EN 302 637-2 V1.4.1 (CAM-PDU-Descriptions version 2,
// ItsPduHeader protocolVersion 2, messageID 2; BTP-B port 2001). Wireshark 4.0 dissects it as
// "its.message.cam".
//
// The whole v2 CAM is modelled, so a received CAM is decoded completely (every container, every
// constraint) before anything is believed; unknown extension additions are skipped as the
// standard requires. Values are wire values (units in the comments); CamReceiver turns them
// into SI units and site metres.
//
//   Cam cam;  cam.header.station_id = 1234;  cam.basic.station_type = kStationPassengerCar;
//   std::vector<uint8_t> pdu = EncodeCam(cam);      // UPER
//   Cam back = DecodeCam(pdu.data(), pdu.size());   // throws UperError on any defect
//
// Errors: EncodeCam throws core::Error for a value outside its constraint; DecodeCam throws
// UperError (truncated / constraint / trailing / unsupported) naming the field.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/types.h"
#include "v2x/its_container.h"

namespace p2cws::v2x {

// DF VehicleLength (vehicleLengthValue 1..1023, 0.1 m; confidence indication ENUMERATED 0..4).
struct VehicleLength {
  int value = 1023;
  int confidence_indication = 4;
};

// DF Curvature (value -1023..1023, 1/10000 m^-1; confidence ENUMERATED 0..7).
struct Curvature {
  int value = 1023;
  int confidence = 7;
};

// DF YawRate (value -32766..32767, 0.01 deg/s; confidence ENUMERATED 0..8).
struct YawRate {
  int value = 32767;
  int confidence = 8;
};

// DF SteeringWheelAngle (value -511..512, 1.5 deg; confidence 1..127).
struct SteeringWheelAngle {
  int value = 512;
  int confidence = 127;
};

// DF CenDsrcTollingZone (extensible).
struct CenDsrcTollingZone {
  int32_t latitude = kLatitudeUnavailable;
  int32_t longitude = kLongitudeUnavailable;
  std::optional<uint32_t> zone_id;  // ProtectedZoneID (0..134217727)
};

struct BasicVehicleContainerHighFrequency {
  Heading heading;
  Speed speed;
  int drive_direction = 2;  // DriveDirection ENUMERATED forward(0) backward(1) unavailable(2)
  VehicleLength vehicle_length;
  int vehicle_width = 62;  // VehicleWidth (1..62), 0.1 m, 62 = unavailable
  Acceleration longitudinal_acceleration;
  Curvature curvature;
  int curvature_calculation_mode = 2;  // ENUMERATED (0..2, ...); -1 = an extension value
  YawRate yaw_rate;
  std::optional<uint8_t> acceleration_control;  // BIT STRING (SIZE(7)), bit 0 = MSB of 7
  std::optional<int> lane_position;             // LanePosition (-1..14)
  std::optional<SteeringWheelAngle> steering_wheel_angle;
  std::optional<Acceleration> lateral_acceleration;
  std::optional<Acceleration> vertical_acceleration;
  std::optional<int> performance_class;  // PerformanceClass (0..7)
  std::optional<CenDsrcTollingZone> cen_dsrc_tolling_zone;
};

// DF ProtectedCommunicationZone (extensible).
struct ProtectedCommunicationZone {
  int zone_type = 0;  // ProtectedZoneType: 0 permanentCenDsrcTolling, 1 temporary (extension)
  std::optional<int64_t> expiry_time;  // TimestampIts
  int32_t latitude = kLatitudeUnavailable;
  int32_t longitude = kLongitudeUnavailable;
  std::optional<int> radius_m;      // ProtectedZoneRadius (1..255, ...)
  std::optional<uint32_t> zone_id;  // ProtectedZoneID (0..134217727)
};
constexpr size_t kProtectedZonesMax = 16;

struct RsuContainerHighFrequency {
  std::vector<ProtectedCommunicationZone> protected_zones;  // SIZE(1..16); empty = absent
};

// DE ExteriorLights (ETSI TS 102 894-2 CDD), BIT STRING (SIZE(8)): bit 0 is the octet's MSB.
constexpr uint8_t kLowBeamHeadlightsOn = 0x80;     // bit 0
constexpr uint8_t kHighBeamHeadlightsOn = 0x40;    // bit 1
constexpr uint8_t kLeftTurnSignalOn = 0x20;        // bit 2
constexpr uint8_t kRightTurnSignalOn = 0x10;       // bit 3
constexpr uint8_t kDaytimeRunningLightsOn = 0x08;  // bit 4
constexpr uint8_t kReverseLightOn = 0x04;          // bit 5
constexpr uint8_t kFogLightOn = 0x02;              // bit 6
constexpr uint8_t kParkingLightsOn = 0x01;         // bit 7
// The turn indicator of an exteriorLights value: left or right when that turn signal alone is
// on; none when neither or both (hazard lights) are. The other lights do not matter.
core::Indicator IndicatorFromExteriorLights(uint8_t exterior_lights);

struct BasicVehicleContainerLowFrequency {
  int vehicle_role = 0;         // VehicleRole ENUMERATED (0..15)
  uint8_t exterior_lights = 0;  // BIT STRING (SIZE(8)), lowBeamHeadlightsOn = MSB
  PathHistory path_history;
};

// DF ClosedLanes (extensible, all optional).
struct ClosedLanes {
  std::optional<int> inner_hard_shoulder_status;  // HardShoulderStatus ENUMERATED (0..2)
  std::optional<int> outer_hard_shoulder_status;
  std::optional<std::vector<bool>> driving_lane_status;  // BIT STRING (SIZE(1..13))
};

// SpecialVehicleContainer CHOICE, flattened: `kind` says which alternative, the fields that
// alternative has are the ones used.
struct SpecialVehicleContainer {
  enum Kind {
    kPublicTransport = 0,
    kSpecialTransport = 1,
    kDangerousGoods = 2,
    kRoadWorks = 3,
    kRescue = 4,
    kEmergency = 5,
    kSafetyCar = 6,
  };
  Kind kind = kRescue;
  bool embarkation_status = false;              // public transport
  std::optional<int> pt_activation_type;        // PtActivationType (0..255)
  std::vector<uint8_t> pt_activation_data;      // OCTET STRING (SIZE(1..20))
  uint8_t special_transport_type = 0;           // BIT STRING (SIZE(4))
  uint8_t light_bar_siren_in_use = 0;           // BIT STRING (SIZE(2))
  int dangerous_goods_basic = 0;                // DangerousGoodsBasic ENUMERATED (0..19)
  std::optional<int> roadworks_sub_cause_code;  // (0..255)
  std::optional<ClosedLanes> closed_lanes;
  std::optional<CauseCode> incident_indication;  // emergency, safety car
  std::optional<uint8_t> emergency_priority;     // BIT STRING (SIZE(2))
  std::optional<int> traffic_rule;               // TrafficRule ENUMERATED (0..3, ...)
  std::optional<int> speed_limit_kmh;            // SpeedLimit (1..255)
};

struct Cam {
  ItsPduHeader header{2, kMessageIdCam, 0};
  uint16_t generation_delta_time = 0;  // TimestampIts mod 65536, ms
  int station_type = kStationUnknown;  // BasicContainer.stationType
  ReferencePosition reference_position;
  // HighFrequencyContainer CHOICE: exactly one of these two is set.
  std::optional<BasicVehicleContainerHighFrequency> vehicle_hf;
  std::optional<RsuContainerHighFrequency> rsu_hf;
  std::optional<BasicVehicleContainerLowFrequency> low_frequency;
  std::optional<SpecialVehicleContainer> special_vehicle;
};

std::vector<uint8_t> EncodeCam(const Cam& cam);
// Decodes the complete PDU: all bits up to the final octet's zero padding must belong to it.
Cam DecodeCam(const uint8_t* data, size_t size);

}  // namespace p2cws::v2x
