// Sample MAPEM / SPATEM shared by the V2X tests and the fuzz seed-corpus generator.
//
// The intersection (metres east / north of the refPoint, Munich Marienplatz, 520 m):
//   lane 1  ingress, eastbound, y = -1.75, stop line at x = -8; nodes (-8, -1.75) then 72 m west.
//           connectsTo lane 2 (straight, signal group 1) and lane 3 (left, group 2).
//   lane 2  egress east, y = -1.75, from x = 8 to 80.
//   lane 3  egress north, x = 1.75, from y = 8 to 80.
//   lane 4  crosswalk across the north arm: centre-line (-7, 11.5) -> (7, 11.5), width 3.5 m
//           - 0.5 m (dWidth) = 3 m; connectsTo itself with signal group 3 (pedestrian signal).
//   lane 5  bike lane (not a vehicle lane: skipped by `site from-mapem`).
//   lane 6  ingress, computed: lane 1 shifted 3.5 m south (y = -5.25); connectsTo lane 7 with
//           group 4 and no maneuver bits (the right turn comes from the geometry).
//   lane 7  egress south, x = -1.75, from y = -8 to -80.
// laneWidth 350 cm.
#pragma once

#include <utility>
#include <vector>

#include "v2x/mapem.h"

namespace p2cws::v2x::testing {

// Concatenates (value, bits) fields MSB first and pads with zeros to an octet: the layout of a
// known-answer table below, nothing of the encoder's.
inline std::vector<uint8_t> Pack(const std::vector<std::pair<uint64_t, int>>& fields) {
  std::vector<uint8_t> out;
  size_t bit = 0;
  for (const auto& [v, n] : fields) {
    for (int i = n - 1; i >= 0; --i) {
      if (bit % 8 == 0) out.push_back(0);
      if ((v >> i) & 1) out.back() |= static_cast<uint8_t>(0x80 >> (bit % 8));
      ++bit;
    }
  }
  return out;
}

// A SPATEM (intersection 12, signal group 1 protected green, minEndTime 8050, likelyTime 8075)
// with a regional extension (addGrpC, regionId 3) on the SPAT and on the MovementState, an
// advisory speed (greenwave, 139) and a maneuver assist entry (connection 9, queue 250 m), laid
// out field by field: what our decoder must skip, and tshark must dissect.
inline std::vector<uint8_t> SpatemWithExtrasPdu() {
  return Pack(
      {
          {2, 8},    {4, 8},     {1, 32},  // ItsPduHeader
          {0, 1},    {1, 3},               // SPAT: ext; timeStamp 0, name 0, regional 1
          {0, 5},                          // intersections: 1
          {0, 1},    {2, 6},  // IntersectionState: ext; ..., maneuverAssistList 1, regional 0
          {0, 1},    {12, 16},   {1, 7},
          {0, 16},   {0, 8},                  // id, revision, status, states: 1
          {0, 1},    {1, 3},                  // MovementState: ext; name 0, assist 0, regional 1
          {1, 8},    {0, 4},                  // signalGroup 1, state-time-speed: 1
          {0, 1},    {6, 3},                  // MovementEvent: ext; timing 1, speeds 1, regional 0
          {6, 4},                             // eventState
          {4, 5},    {8050, 16}, {8075, 16},  // timing: likelyTime present
          {0, 4},                             // speeds SIZE(1..16): 1
          {0, 1},    {16, 5},  // AdvisorySpeed: ext; speed 1, confidence/distance/class/regional 0
          {0, 1},    {1, 2},   // type: root, greenwave (1 of 4)
          {139, 9},            // SpeedAdvice (0..500)
          {0, 2},    {3, 8},     {1, 8},
          {0xAB, 8},             // MovementState.regional: 1 item, addGrpC, 1 octet
          {0, 4},                // maneuverAssistList: 1
          {0, 1},    {16, 5},    // ConnectionManeuverAssist: ext; queueLength 1
          {9, 8},    {250, 14},  // connectionID 9, queueLength 250 (ZoneLength 0..10000)
          {0, 2},    {3, 8},     {2, 8},
          {0xCD, 8}, {0xEF, 8},  // SPAT.regional: addGrpC, 2 octets
      });
}

inline NodeXY Xy(int x_cm, int y_cm) {
  NodeXY n;
  n.x_cm = x_cm;
  n.y_cm = y_cm;
  return n;
}

inline GenericLane SampleLane(int id, uint8_t dir, LaneType type, std::vector<NodeXY> nodes) {
  GenericLane l;
  l.lane_id = id;
  l.attributes.directional_use = dir;
  l.attributes.type = type;
  l.nodes = std::move(nodes);
  return l;
}

inline Mapem SampleIntersectionMapem() {
  Mapem m;
  m.header.station_id = 77;
  m.map.msg_issue_revision = 3;
  m.map.time_stamp = 123456;
  m.map.layer_type = 3;  // intersectionData
  IntersectionGeometry g;
  g.name = "Marienplatz test";
  g.id = {std::nullopt, 12};
  g.revision = 2;
  g.ref_point = {481371540, 115761240, 5200};
  g.lane_width_cm = 350;
  g.speed_limits = {{5, 694}};  // vehicleMaxSpeed 50 km/h = 13.89 m/s in 0.02 m/s
  GenericLane l1 = SampleLane(1, kLaneIngress, LaneType::kVehicle, {Xy(-800, -175), Xy(-7200, 0)});
  l1.ingress_approach = 1;
  l1.maneuvers = kManeuverStraight | kManeuverLeft;
  l1.attributes.shared_with = 1u << 3;  // individualMotorizedVehicleTraffic
  Connection straight;
  straight.lane = 2;
  straight.maneuver = kManeuverStraight;
  straight.signal_group = 1;
  Connection left;
  left.lane = 3;
  left.maneuver = kManeuverLeft;
  left.signal_group = 2;
  l1.connects_to = {straight, left};
  l1.nodes[0].has_attributes = true;
  l1.nodes[0].local_node = {kNodeAttributeStopLine};
  GenericLane l2 = SampleLane(2, kLaneEgress, LaneType::kVehicle, {Xy(800, -175), Xy(7200, 0)});
  l2.egress_approach = 2;
  GenericLane l3 = SampleLane(3, kLaneEgress, LaneType::kVehicle, {Xy(175, 800), Xy(0, 7200)});
  l3.egress_approach = 3;
  GenericLane l4 = SampleLane(4, kLaneIngress | kLaneEgress, LaneType::kCrosswalk,
                              {Xy(-700, 1150), Xy(1400, 0)});
  l4.attributes.type_bits = 1u << 5;  // hasPushToWalkButton
  l4.nodes[0].has_attributes = true;
  l4.nodes[0].d_width_cm = -50;
  Connection walk;
  walk.lane = 4;
  walk.signal_group = 3;
  l4.connects_to = {walk};
  GenericLane l5 = SampleLane(5, kLaneIngress, LaneType::kBikeLane, {Xy(-800, -400), Xy(-3000, 0)});
  GenericLane l6 = SampleLane(6, kLaneIngress, LaneType::kVehicle, {});
  l6.computed = ComputedLane{1, 0, -350, std::nullopt, std::nullopt, std::nullopt};
  Connection right;
  right.lane = 7;
  right.signal_group = 4;
  right.connection_id = 9;
  l6.connects_to = {right};
  GenericLane l7 = SampleLane(7, kLaneEgress, LaneType::kVehicle, {Xy(-175, -800), Xy(0, -7200)});
  g.lanes = {l1, l2, l3, l4, l5, l6, l7};
  m.map.intersections.push_back(g);
  return m;
}

// SPATEM of intersection 12 at 2023-11-14T22:13:20Z (moy 457813 = 317 days + 22:13, 20 s into the
// minute; 13 min 20 s into the hour = TimeMark 8000):
//   group 1 green (protected), minEndTime +5 s, likelyTime +7.5 s, maxEndTime +12 s, then amber;
//   group 2 red, minEndTime +30 s; group 3 (pedestrians) stop-And-Remain, no timing;
//   group 4 permissive clearance (amber), minEndTime +2 s.
inline Spatem SampleSpatem() {
  Spatem s;
  s.header.station_id = 77;
  IntersectionState is;
  is.id = {std::nullopt, 12};
  is.revision = 2;
  is.status = 1u << 6;  // trafficDependentOperation
  is.moy = 457813;
  is.time_stamp = 20000;
  MovementState g1;
  g1.signal_group = 1;
  TimeChangeDetails t1;
  t1.min_end_time = 8050;
  t1.max_end_time = 8120;
  t1.likely_time = 8075;
  t1.confidence = 12;
  g1.events = {{MovementPhaseState::kProtectedMovementAllowed, t1},
               {MovementPhaseState::kProtectedClearance, std::nullopt}};
  MovementState g2;
  g2.signal_group = 2;
  TimeChangeDetails t2;
  t2.min_end_time = 8300;
  g2.events = {{MovementPhaseState::kStopAndRemain, t2}};
  MovementState g3;
  g3.signal_group = 3;
  g3.movement_name = "walk north";
  g3.events = {{MovementPhaseState::kStopAndRemain, std::nullopt}};
  MovementState g4;
  g4.signal_group = 4;
  TimeChangeDetails t4;
  t4.min_end_time = 8020;
  g4.events = {{MovementPhaseState::kPermissiveClearance, t4}};
  is.states = {g1, g2, g3, g4};
  s.spat.intersections.push_back(is);
  return s;
}

// The sample intersection with every optional component the codec models set, and values at
// the ends of their ranges (node-XY6, DrivenLineOffsetLg, extreme scales).
inline Mapem EveryComponentMapem() {
  Mapem full = SampleIntersectionMapem();
  full.map.layer_id = 7;
  IntersectionGeometry& g = full.map.intersections[0];
  g.id.region = 3;
  g.speed_limits.push_back({13 - 1, 8191});
  GenericLane& l = g.lanes[0];
  l.name = "east approach";
  l.overlays = {2, 3};
  l.nodes[1].has_attributes = true;
  l.nodes[1].disabled = {1, 37};
  l.nodes[1].enabled = {2};
  l.nodes[1].d_elevation_cm = -3;
  l.nodes.push_back(Xy(30000, -30000));
  l.connects_to[0].remote_intersection = IntersectionReferenceId{5, 13};
  l.connects_to[0].user_class = 4;
  g.lanes[5].computed->rotate_xy = 14400;
  g.lanes[5].computed->scale_x = -2048;
  g.lanes[5].computed->scale_y = 2047;
  g.lanes[5].computed->offset_x_cm = 30000;
  return full;
}

// The sample SPATEM with every optional component set, and a second intersection.
inline Spatem EveryComponentSpatem() {
  Spatem sfull = SampleSpatem();
  sfull.spat.time_stamp = 527040;
  sfull.spat.name = "SPAT";
  IntersectionState& is = sfull.spat.intersections[0];
  is.name = "x";
  is.enabled_lanes = {1, 2, 255};
  is.states[0].events[0].timing->start_time = 0;
  is.states[0].events[0].timing->next_time = 36001;
  sfull.spat.intersections.push_back(is);
  return sfull;
}

}  // namespace p2cws::v2x::testing
