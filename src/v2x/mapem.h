// MAPEM and SPATEM — the ETSI TS 103 301 messages that carry the ISO TS 19091 profile of SAE
// J2735 MapData (an intersection's lanes, crosswalks and connections) and SPAT (the state of its
// signal groups), in the form Wireshark 4.0's `its` dissector decodes: ItsPduHeader
// (protocolVersion 2, messageID 5 = MAPEM, 4 = SPATEM; BTP-B ports 2003 / 2004), then the DSRC
// module `DSRC { iso (1) standard (0) signalizedIntersection (19091) profilec (2) dsrc (2)
// version2 (2) }` bodies, UPER.
//
// Modelled (docs/V2X.md "MAPEM / SPATEM"):
//   MapData: timeStamp, msgIssueRevision, layerType, layerID, intersections. Per
//     IntersectionGeometry: name, id, revision, refPoint (Position3D), laneWidth, speedLimits,
//     laneSet. Per GenericLane: laneID, name, ingress/egressApproach, laneAttributes (directional
//     use, sharing, the LaneTypeAttributes alternative and its bits), maneuvers, nodeList (node-XY1
//     .. node-XY6 offsets with NodeAttributeSetXY localNode / disabled / enabled / dWidth /
//     dElevation, or a ComputedLane), connectsTo (connectingLane lane + maneuver,
//     remoteIntersection, signalGroup, userClass, connectionID) and overlays.
//   SPAT: timeStamp, name, intersections. Per IntersectionState: name, id, revision, status, moy,
//     timeStamp, enabledLanes, states. Per MovementState: movementName, signalGroup,
//     state-time-speed; per MovementEvent: eventState and timing (TimeChangeDetails).
// Read and dropped: regional extensions (REG-EXT-ID-AND-TYPE, e.g. addGrpC: their values are
// open types, skipped whole), SPAT advisory speeds and maneuverAssistList; so is every unknown
// extension addition of a SEQUENCE (X.691 19.9), as the CAM / DENM / CPM decoders do. The encoder
// sends none of them. Refused on decode with UperFailure::kUnsupported (valid, not modelled):
// roadSegments, dataParameters, restrictionList, preemptPriorityData, node-LatLon and regional
// node offsets, NodeAttributeSetXY.data, extension values of enumerations and extension
// alternatives of CHOICEs.
//
// Node offsets are centimetres east (x) and north (y) of the previous node; the first node's of
// the intersection's refPoint (J2735 NodeSetXY). TimeMark is tenths of a second within the UTC
// hour (0..35999, 36000 a leap second, 36001 unknown).
//
//   Mapem m;  m.header.station_id = 77;
//   IntersectionGeometry g;  g.id.id = 12;  g.ref_point = {481371540, 115761240, {}};
//   GenericLane l;  l.lane_id = 1;  l.nodes.resize(2);  l.nodes[0].x_cm = -800;  ...
//   g.lanes.push_back(l);
//   m.map.intersections.push_back(g);
//   std::vector<uint8_t> pdu = EncodeMapem(m);        // throws core::Error on a bad value
//   Mapem back = DecodeMapem(pdu.data(), pdu.size());  // throws UperError
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "v2x/its_container.h"

namespace p2cws::v2x {

// TS 102 894-2 ItsPduHeader messageID: spatem(4), mapem(5) (tshark: 131076 its.message.spatem,
// 131077 its.message.mapem).
constexpr uint8_t kMessageIdSpatem = 4;
constexpr uint8_t kMessageIdMapem = 5;
constexpr uint8_t kMapemProtocolVersion = 2;  // TS 103 301: ItsPduHeader of MAPEM / SPATEM
constexpr int kTimeMarkUnknown = 36001;       // TimeMark (0..36001)
constexpr int kTimeMarkLeapSecond = 36000;

// DF IntersectionReferenceID: region RoadRegulatorID (0..65535) OPTIONAL, id (0..65535).
struct IntersectionReferenceId {
  std::optional<int> region;
  int id = 0;
};

// DF Position3D: lat / long in 0.1 micro-degree, elevation (-4096..61439) in decimetres.
struct Position3D {
  int32_t latitude = 0;
  int32_t longitude = 0;
  std::optional<int> elevation_dm;
};

// DE AllowedManeuvers BIT STRING (SIZE(12)): bit i of the mask is named bit i.
enum ManeuverBit : uint16_t {
  kManeuverStraight = 1u << 0,
  kManeuverLeft = 1u << 1,
  kManeuverRight = 1u << 2,
  kManeuverUTurn = 1u << 3,
  kManeuverLeftOnRed = 1u << 4,
  kManeuverRightOnRed = 1u << 5,
  kManeuverLaneChange = 1u << 6,
  kManeuverNoStopping = 1u << 7,
  kManeuverYieldAlways = 1u << 8,
  kManeuverGoWithHalt = 1u << 9,
  kManeuverCaution = 1u << 10,
};

// DE LaneDirection BIT STRING (SIZE(2)).
constexpr uint8_t kLaneIngress = 1u << 0;
constexpr uint8_t kLaneEgress = 1u << 1;

// LaneTypeAttributes CHOICE, root alternatives in order; each carries a BIT STRING (bit i of
// `type_bits` is named bit i): SIZE(8, ...) for vehicle, SIZE(16) for the others.
enum class LaneType {
  kVehicle = 0,
  kCrosswalk,
  kBikeLane,
  kSidewalk,
  kMedian,
  kStriping,
  kTrackedVehicle,
  kParking
};

struct LaneAttributes {
  uint8_t directional_use = 0;  // LaneDirection bits (kLaneIngress / kLaneEgress)
  uint16_t shared_with = 0;     // LaneSharing, 10 bits
  LaneType type = LaneType::kVehicle;
  uint16_t type_bits = 0;
};

// DF NodeAttributeSetXY (present when `has_attributes`): NodeAttributeXY values (ENUMERATED,
// 12 root values: 1 stopLine, ...) and SegmentAttributeXY values (38 root values).
struct NodeXY {
  int x_cm = 0;  // Offset-B10 .. Offset-B16 (the encoder picks the smallest node-XYn)
  int y_cm = 0;
  bool has_attributes = false;
  std::vector<int> local_node;        // SIZE(1..8); empty = absent
  std::vector<int> disabled;          // SIZE(1..8); empty = absent
  std::vector<int> enabled;           // SIZE(1..8); empty = absent
  std::optional<int> d_width_cm;      // Offset-B10
  std::optional<int> d_elevation_cm;  // Offset-B10
};
constexpr int kNodeAttributeStopLine = 1;

// DF ComputedLane: a lane drawn as a copy of `reference_lane_id` shifted by the offsets (cm;
// DrivenLineOffsetSm -2047..2047 or Lg -32767..32767, the encoder picks), optionally rotated
// (Angle, 0.0125 deg) and scaled (Scale-B12, 0.05 %).
struct ComputedLane {
  int reference_lane_id = 0;
  int offset_x_cm = 0;
  int offset_y_cm = 0;
  std::optional<int> rotate_xy;
  std::optional<int> scale_x;
  std::optional<int> scale_y;
};

// DF Connection with its DF ConnectingLane.
struct Connection {
  int lane = 0;                      // connectingLane.lane (LaneID)
  std::optional<uint16_t> maneuver;  // connectingLane.maneuver (AllowedManeuvers)
  std::optional<IntersectionReferenceId> remote_intersection;
  std::optional<int> signal_group;   // SignalGroupID (0..255)
  std::optional<int> user_class;     // RestrictionClassID (0..255)
  std::optional<int> connection_id;  // LaneConnectionID (0..255)
};

struct GenericLane {
  int lane_id = 0;                      // LaneID (0..255)
  std::optional<std::string> name;      // DescriptiveName, IA5String (SIZE(1..63))
  std::optional<int> ingress_approach;  // ApproachID (0..15)
  std::optional<int> egress_approach;
  LaneAttributes attributes;
  std::optional<uint16_t> maneuvers;
  std::vector<NodeXY> nodes;  // NodeSetXY SIZE(2..63), when `computed` is absent
  std::optional<ComputedLane> computed;
  std::vector<Connection> connects_to;  // SIZE(1..16); empty = absent
  std::vector<int> overlays;            // OverlayLaneList SIZE(1..5); empty = absent
};

// DF RegulatorySpeedLimit: type SpeedLimitType (13 root values), speed Velocity (0.02 m/s).
struct SpeedLimit {
  int type = 0;
  int speed = 0;
};

struct IntersectionGeometry {
  std::optional<std::string> name;
  IntersectionReferenceId id;
  int revision = 0;  // MsgCount (0..127)
  Position3D ref_point;
  std::optional<int> lane_width_cm;      // LaneWidth (0..32767)
  std::vector<SpeedLimit> speed_limits;  // SIZE(1..9); empty = absent
  std::vector<GenericLane> lanes;        // LaneList SIZE(1..255)
};

struct MapData {
  std::optional<int> time_stamp;                    // MinuteOfTheYear (0..527040)
  int msg_issue_revision = 0;                       // MsgCount
  std::optional<int> layer_type;                    // LayerType (8 root values; 3 intersectionData)
  std::optional<int> layer_id;                      // LayerID (0..100)
  std::vector<IntersectionGeometry> intersections;  // SIZE(1..32); empty = absent
};

struct Mapem {
  ItsPduHeader header{kMapemProtocolVersion, kMessageIdMapem, 0};
  MapData map;
};

// DE MovementPhaseState (no extension marker).
enum class MovementPhaseState {
  kUnavailable = 0,
  kDark = 1,
  kStopThenProceed = 2,
  kStopAndRemain = 3,
  kPreMovement = 4,
  kPermissiveMovementAllowed = 5,
  kProtectedMovementAllowed = 6,
  kPermissiveClearance = 7,
  kProtectedClearance = 8,
  kCautionConflictingTraffic = 9,
};
const char* MovementPhaseStateName(MovementPhaseState s);  // the ASN.1 identifier

// DF TimeChangeDetails: TimeMark values, tenths of a second within the UTC hour.
struct TimeChangeDetails {
  std::optional<int> start_time;
  int min_end_time = kTimeMarkUnknown;
  std::optional<int> max_end_time;
  std::optional<int> likely_time;
  std::optional<int> confidence;  // TimeIntervalConfidence (0..15)
  std::optional<int> next_time;
};

struct MovementEvent {
  MovementPhaseState event_state = MovementPhaseState::kUnavailable;
  std::optional<TimeChangeDetails> timing;
};

struct MovementState {
  std::optional<std::string> movement_name;
  int signal_group = 0;               // SignalGroupID (0..255)
  std::vector<MovementEvent> events;  // state-time-speed, SIZE(1..16): now, then later phases
};

struct IntersectionState {
  std::optional<std::string> name;
  IntersectionReferenceId id;
  int revision = 0;                   // MsgCount
  uint16_t status = 0;                // IntersectionStatusObject, 16 bits (bit i = named bit i)
  std::optional<int> moy;             // MinuteOfTheYear
  std::optional<int> time_stamp;      // DSecond (0..65535), ms within the minute
  std::vector<int> enabled_lanes;     // SIZE(1..16); empty = absent
  std::vector<MovementState> states;  // MovementList SIZE(1..255)
};

struct Spat {
  std::optional<int> time_stamp;  // MinuteOfTheYear
  std::optional<std::string> name;
  std::vector<IntersectionState> intersections;  // SIZE(1..32)
};

struct Spatem {
  ItsPduHeader header{kMapemProtocolVersion, kMessageIdSpatem, 0};
  Spat spat;
};

std::vector<uint8_t> EncodeMapem(const Mapem& m);
Mapem DecodeMapem(const uint8_t* data, size_t size);
std::vector<uint8_t> EncodeSpatem(const Spatem& s);
Spatem DecodeSpatem(const uint8_t* data, size_t size);

}  // namespace p2cws::v2x
