// DENM — Decentralized Environmental Notification Message, EN 302 637-3 V1.3.1
// (DENM-PDU-Descriptions version 2, ItsPduHeader protocolVersion 2, messageID 1; BTP-B port
// 2002). Wireshark 4.0 dissects it as "its.message.denm".
//
// Modelled: the management container (actionID, detection / reference time, termination, event
// position, relevance distance and traffic direction, validity duration, transmission interval,
// station type), the situation container (information quality, cause, linked cause, event
// history) and the location container (event speed, heading, traces, road type). The à-la-carte
// container is not sent by P2CWS; the decoder refuses a DENM that carries one (kUnsupported).
//
//   Denm d;  d.header.station_id = 77;  d.action_id = {77, 1};
//   d.situation = SituationContainer{};  d.situation->event_type = {kCauseCollisionRisk, 4};
//   std::vector<uint8_t> pdu = EncodeDenm(d);
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "v2x/its_container.h"

namespace p2cws::v2x {

struct ActionId {
  uint32_t originating_station_id = 0;
  uint16_t sequence_number = 0;  // SequenceNumber (0..65535)
};

// DF EventPoint (of DF EventHistory, SIZE(1..23)).
struct EventPoint {
  int delta_latitude = kDeltaLatLonUnavailable;
  int delta_longitude = kDeltaLatLonUnavailable;
  int delta_altitude = kDeltaAltitudeUnavailable;
  int event_delta_time = 0;  // PathDeltaTime, 10 ms; 0 = absent
  int information_quality = 0;
};

struct SituationContainer {
  int information_quality = 0;  // InformationQuality (0..7), 0 = unavailable
  CauseCode event_type;
  std::optional<CauseCode> linked_cause;
  std::vector<EventPoint> event_history;  // SIZE(1..23); empty = absent
};

struct LocationContainer {
  std::optional<Speed> event_speed;
  std::optional<Heading> event_position_heading;
  std::vector<PathHistory> traces{PathHistory{}};  // Traces SIZE(1..7) OF PathHistory
  std::optional<int> road_type;                    // RoadType ENUMERATED (0..3)
};

enum class Termination { kCancellation = 0, kNegation = 1 };

constexpr int kValidityDurationDefault_s = 600;  // defaultValidity
constexpr size_t kEventHistoryMax = 23;
constexpr size_t kTracesMax = 7;

struct Denm {
  ItsPduHeader header{2, kMessageIdDenm, 0};
  // ManagementContainer.
  ActionId action_id;
  int64_t detection_time = 0;  // TimestampIts, ms
  int64_t reference_time = 0;  // TimestampIts, ms
  std::optional<Termination> termination;
  ReferencePosition event_position;
  std::optional<int> relevance_distance;                 // ENUMERATED lessThan50m(0) .. over10km(7)
  std::optional<int> relevance_traffic_direction;        // ENUMERATED allTrafficDirections(0) .. 3
  int validity_duration_s = kValidityDurationDefault_s;  // ValidityDuration (0..86400), s
  std::optional<int> transmission_interval_ms;           // TransmissionInterval (1..10000), ms
  int station_type = kStationRoadSideUnit;
  std::optional<SituationContainer> situation;
  std::optional<LocationContainer> location;
};

std::vector<uint8_t> EncodeDenm(const Denm& denm);
Denm DecodeDenm(const uint8_t* data, size_t size);

}  // namespace p2cws::v2x
