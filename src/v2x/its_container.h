// ETSI ITS common data dictionary, the subset CAM / DENM / CPM use: TS 102 894-2 V1.3.1, ASN.1
// module ITS-Container version 2 — the version EN 302 637-2 V1.4.1 (CAM), EN 302 637-3 V1.3.1
// (DENM) and TR 103 562 V2.1.1 (CPM) import, and the one Wireshark 4.0's `its` dissector uses.
//
// Structs hold wire values in the DE's own units (named in the comments) and default to the DE's
// "unavailable" value where it has one; conversion from SI units lives in the message builders.
// Encode*/Decode* follow the ASN.1 component order exactly; decoders check every constraint.
//
//   ReferencePosition p;  p.latitude = 481371540;  p.longitude = 115761240;   // 0.1 micro-degree
//   BitWriter w;  EncodeReferencePosition(w, p);                               // 111 bits
#pragma once

#include <cstdint>
#include <vector>

#include "v2x/uper.h"

namespace p2cws::v2x {

// ---- DE value ranges and sentinels (TS 102 894-2 annex A) ---------------------------------------
constexpr int32_t kLatitudeUnavailable = 900000001;      // Latitude (-900000000..900000001)
constexpr int32_t kLongitudeUnavailable = 1800000001;    // Longitude (-1800000000..1800000001)
constexpr int kSemiAxisUnavailable = 4095;               // SemiAxisLength (0..4095), cm
constexpr int kHeadingValueUnavailable = 3601;           // HeadingValue (0..3601), 0.1 deg
constexpr int kAltitudeUnavailable = 800001;             // AltitudeValue (-100000..800001), cm
constexpr int kAltitudeConfidenceUnavailable = 15;       // AltitudeConfidence, 16 values
constexpr int kHeadingConfidenceUnavailable = 127;       // HeadingConfidence (1..127)
constexpr int kSpeedValueUnavailable = 16383;            // SpeedValue (0..16383), cm/s
constexpr int kSpeedConfidenceUnavailable = 127;         // SpeedConfidence (1..127)
constexpr int kAccelerationUnavailable = 161;            // *AccelerationValue (-160..161), 0.1 m/s2
constexpr int kAccelerationConfidenceUnavailable = 102;  // AccelerationConfidence (0..102)
constexpr int kDeltaLatLonUnavailable = 131072;   // DeltaLatitude/Longitude (-131071..131072)
constexpr int kDeltaAltitudeUnavailable = 12800;  // DeltaAltitude (-12700..12800)

enum StationTypeValue : uint8_t {  // DE StationType (0..255)
  kStationUnknown = 0,
  kStationPedestrian = 1,
  kStationCyclist = 2,
  kStationMoped = 3,
  kStationMotorcycle = 4,
  kStationPassengerCar = 5,
  kStationBus = 6,
  kStationLightTruck = 7,
  kStationHeavyTruck = 8,
  kStationTrailer = 9,
  kStationSpecialVehicle = 10,
  kStationTram = 11,
  kStationRoadSideUnit = 15,
};

// DF ItsPduHeader: protocolVersion (0..255), messageID (0..255), stationID (0..2^32-1).
struct ItsPduHeader {
  uint8_t protocol_version = 2;
  uint8_t message_id = 0;
  uint32_t station_id = 0;
};
constexpr uint8_t kMessageIdDenm = 1;
constexpr uint8_t kMessageIdCam = 2;
constexpr uint8_t kMessageIdCpm = 14;

// DF ReferencePosition with DF PosConfidenceEllipse and DF Altitude.
struct ReferencePosition {
  int32_t latitude = kLatitudeUnavailable;                   // 0.1 micro-degree, north positive
  int32_t longitude = kLongitudeUnavailable;                 // 0.1 micro-degree, east positive
  int semi_major_confidence = kSemiAxisUnavailable;          // cm, 95 % ellipse
  int semi_minor_confidence = kSemiAxisUnavailable;          // cm
  int semi_major_orientation = kHeadingValueUnavailable;     // 0.1 deg from north, clockwise
  int altitude = kAltitudeUnavailable;                       // cm above the WGS84 ellipsoid
  int altitude_confidence = kAltitudeConfidenceUnavailable;  // ENUMERATED index 0..15
};

// DF Heading / DF Speed.
struct Heading {
  int value = kHeadingValueUnavailable;            // 0.1 deg clockwise from WGS84 north
  int confidence = kHeadingConfidenceUnavailable;  // 0.1 deg
};
struct Speed {
  int value = kSpeedValueUnavailable;            // cm/s
  int confidence = kSpeedConfidenceUnavailable;  // cm/s
};

// DF LongitudinalAcceleration / LateralAcceleration / VerticalAcceleration (same layout).
struct Acceleration {
  int value = kAccelerationUnavailable;                 // 0.1 m/s2
  int confidence = kAccelerationConfidenceUnavailable;  // 0.1 m/s2
};

// DF CauseCode (extensible): causeCode (0..255), subCauseCode (0..255).
struct CauseCode {
  uint8_t cause = 0;
  uint8_t sub_cause = 0;
};
constexpr uint8_t kCauseCollisionRisk = 97;         // CauseCodeType collisionRisk
constexpr uint8_t kSubCauseVulnerableRoadUser = 4;  // CollisionRiskSubCauseCode, CDD V1.3.1

// DF DeltaReferencePosition and DF PathPoint; DF PathHistory is SIZE(0..40) OF PathPoint.
struct PathPoint {
  int delta_latitude = kDeltaLatLonUnavailable;    // 0.1 micro-degree
  int delta_longitude = kDeltaLatLonUnavailable;   // 0.1 micro-degree
  int delta_altitude = kDeltaAltitudeUnavailable;  // cm
  int path_delta_time = 0;  // PathDeltaTime (1..65535, ...), 10 ms; 0 = component absent
};
using PathHistory = std::vector<PathPoint>;
constexpr size_t kPathHistoryMax = 40;

void EncodeItsPduHeader(BitWriter& w, const ItsPduHeader& h);
ItsPduHeader DecodeItsPduHeader(BitReader& r);
void EncodeReferencePosition(BitWriter& w, const ReferencePosition& p);
ReferencePosition DecodeReferencePosition(BitReader& r, const char* field);
void EncodeHeading(BitWriter& w, const Heading& h);
Heading DecodeHeading(BitReader& r, const char* field);
void EncodeSpeed(BitWriter& w, const Speed& s);
Speed DecodeSpeed(BitReader& r, const char* field);
void EncodeAcceleration(BitWriter& w, const Acceleration& a);
Acceleration DecodeAcceleration(BitReader& r, const char* field);
void EncodeCauseCode(BitWriter& w, const CauseCode& c);
CauseCode DecodeCauseCode(BitReader& r, const char* field);
void EncodePathHistory(BitWriter& w, const PathHistory& p);
PathHistory DecodePathHistory(BitReader& r, const char* field);
void EncodeTimestampIts(BitWriter& w, int64_t its_ms, const char* field);
int64_t DecodeTimestampIts(BitReader& r, const char* field);

}  // namespace p2cws::v2x
