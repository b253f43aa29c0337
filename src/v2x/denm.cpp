#include "v2x/denm.h"

namespace p2cws::v2x {

namespace {

void EncodeDelta(BitWriter& w, int dlat, int dlon, int dalt) {
  w.WriteConstrained(dlat, -131071, 131072, "deltaLatitude");
  w.WriteConstrained(dlon, -131071, 131072, "deltaLongitude");
  w.WriteConstrained(dalt, -12700, 12800, "deltaAltitude");
}

void EncodeSituation(BitWriter& w, const SituationContainer& s) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(s.linked_cause.has_value());
  w.WriteBool(!s.event_history.empty());
  w.WriteConstrained(s.information_quality, 0, 7, "informationQuality");
  EncodeCauseCode(w, s.event_type);
  if (s.linked_cause) EncodeCauseCode(w, *s.linked_cause);
  if (!s.event_history.empty()) {
    w.WriteLength(s.event_history.size(), 1, kEventHistoryMax, "eventHistory");
    for (const EventPoint& e : s.event_history) {
      w.WriteBool(e.event_delta_time != 0);
      EncodeDelta(w, e.delta_latitude, e.delta_longitude, e.delta_altitude);
      if (e.event_delta_time != 0)
        w.WriteConstrainedExt(e.event_delta_time, 1, 65535, "eventDeltaTime");
      w.WriteConstrained(e.information_quality, 0, 7, "informationQuality");
    }
  }
}

SituationContainer DecodeSituation(BitReader& r) {
  const char* f = "denm.situation";
  const bool ext = r.ReadBool(f);
  const bool has_linked = r.ReadBool(f), has_history = r.ReadBool(f);
  SituationContainer s;
  s.information_quality = static_cast<int>(r.ReadConstrained(0, 7, "denm.informationQuality"));
  s.event_type = DecodeCauseCode(r, "denm.eventType");
  if (has_linked) s.linked_cause = DecodeCauseCode(r, "denm.linkedCause");
  if (has_history) {
    s.event_history.resize(r.ReadLength(1, kEventHistoryMax, "denm.eventHistory"));
    for (EventPoint& e : s.event_history) {
      const bool has_time = r.ReadBool(f);
      e.delta_latitude = static_cast<int>(r.ReadConstrained(-131071, 131072, f));
      e.delta_longitude = static_cast<int>(r.ReadConstrained(-131071, 131072, f));
      e.delta_altitude = static_cast<int>(r.ReadConstrained(-12700, 12800, f));
      if (has_time) {
        bool in_root = true;
        const int64_t t = r.ReadConstrainedExt(1, 65535, f, &in_root);
        e.event_delta_time = in_root ? static_cast<int>(t) : 65535;
      }
      e.information_quality = static_cast<int>(r.ReadConstrained(0, 7, f));
    }
  }
  if (ext) r.SkipSequenceExtensions(f);
  return s;
}

void EncodeLocation(BitWriter& w, const LocationContainer& l) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(l.event_speed.has_value());
  w.WriteBool(l.event_position_heading.has_value());
  w.WriteBool(l.road_type.has_value());
  if (l.event_speed) EncodeSpeed(w, *l.event_speed);
  if (l.event_position_heading) EncodeHeading(w, *l.event_position_heading);
  w.WriteLength(l.traces.size(), 1, kTracesMax, "traces");
  for (const PathHistory& p : l.traces) EncodePathHistory(w, p);
  if (l.road_type) w.WriteEnum(*l.road_type, 4, false, "roadType");
}

LocationContainer DecodeLocation(BitReader& r) {
  const char* f = "denm.location";
  const bool ext = r.ReadBool(f);
  const bool has_speed = r.ReadBool(f), has_heading = r.ReadBool(f), has_road = r.ReadBool(f);
  LocationContainer l;
  if (has_speed) l.event_speed = DecodeSpeed(r, "denm.eventSpeed");
  if (has_heading) l.event_position_heading = DecodeHeading(r, "denm.eventPositionHeading");
  l.traces.resize(r.ReadLength(1, kTracesMax, "denm.traces"));
  for (PathHistory& p : l.traces) p = DecodePathHistory(r, "denm.traces");
  if (has_road) l.road_type = r.ReadEnum(4, false, "denm.roadType");
  if (ext) r.SkipSequenceExtensions(f);
  return l;
}

}  // namespace

std::vector<uint8_t> EncodeDenm(const Denm& d) {
  BitWriter w;
  EncodeItsPduHeader(w, d.header);
  // DecentralizedEnvironmentalNotificationMessage: no extension marker, three OPTIONAL
  // containers (situation, location, alacarte).
  w.WriteBool(d.situation.has_value());
  w.WriteBool(d.location.has_value());
  w.WriteBool(false);  // alacarte: never sent
  // ManagementContainer: extension bit, five presence bits (termination, relevanceDistance,
  // relevanceTrafficDirection, validityDuration [DEFAULT 600: omitted when equal, as
  // CANONICAL-PER does], transmissionInterval).
  const bool validity_present = d.validity_duration_s != kValidityDurationDefault_s;
  w.WriteBool(false);
  w.WriteBool(d.termination.has_value());
  w.WriteBool(d.relevance_distance.has_value());
  w.WriteBool(d.relevance_traffic_direction.has_value());
  w.WriteBool(validity_present);
  w.WriteBool(d.transmission_interval_ms.has_value());
  w.WriteConstrained(d.action_id.originating_station_id, 0, 4294967295LL, "originatingStationID");
  w.WriteConstrained(d.action_id.sequence_number, 0, 65535, "sequenceNumber");
  EncodeTimestampIts(w, d.detection_time, "detectionTime");
  EncodeTimestampIts(w, d.reference_time, "referenceTime");
  if (d.termination) w.WriteEnum(static_cast<int>(*d.termination), 2, false, "termination");
  EncodeReferencePosition(w, d.event_position);
  if (d.relevance_distance) w.WriteEnum(*d.relevance_distance, 8, false, "relevanceDistance");
  if (d.relevance_traffic_direction) {
    w.WriteEnum(*d.relevance_traffic_direction, 4, false, "relevanceTrafficDirection");
  }
  if (validity_present) w.WriteConstrained(d.validity_duration_s, 0, 86400, "validityDuration");
  if (d.transmission_interval_ms) {
    w.WriteConstrained(*d.transmission_interval_ms, 1, 10000, "transmissionInterval");
  }
  w.WriteConstrained(d.station_type, 0, 255, "stationType");
  if (d.situation) EncodeSituation(w, *d.situation);
  if (d.location) EncodeLocation(w, *d.location);
  return w.Finish();
}

Denm DecodeDenm(const uint8_t* data, size_t size) {
  BitReader r(data, size);
  Denm d;
  d.header = DecodeItsPduHeader(r);
  const bool has_situation = r.ReadBool("denm"), has_location = r.ReadBool("denm");
  if (r.ReadBool("denm")) {
    throw UperError(UperFailure::kUnsupported, "denm.alacarte: container not supported");
  }
  const char* f = "denm.management";
  const bool ext = r.ReadBool(f);
  bool opt[5];
  for (bool& b : opt) b = r.ReadBool(f);
  d.action_id.originating_station_id =
      static_cast<uint32_t>(r.ReadConstrained(0, 4294967295LL, "denm.actionID"));
  d.action_id.sequence_number = static_cast<uint16_t>(r.ReadConstrained(0, 65535, "denm.actionID"));
  d.detection_time = DecodeTimestampIts(r, "denm.detectionTime");
  d.reference_time = DecodeTimestampIts(r, "denm.referenceTime");
  if (opt[0]) d.termination = static_cast<Termination>(r.ReadEnum(2, false, "denm.termination"));
  d.event_position = DecodeReferencePosition(r, "denm.eventPosition");
  if (opt[1]) d.relevance_distance = r.ReadEnum(8, false, "denm.relevanceDistance");
  if (opt[2])
    d.relevance_traffic_direction = r.ReadEnum(4, false, "denm.relevanceTrafficDirection");
  if (opt[3]) {
    d.validity_duration_s = static_cast<int>(r.ReadConstrained(0, 86400, "denm.validityDuration"));
  }
  if (opt[4]) {
    d.transmission_interval_ms =
        static_cast<int>(r.ReadConstrained(1, 10000, "denm.transmissionInterval"));
  }
  d.station_type = static_cast<int>(r.ReadConstrained(0, 255, "denm.stationType"));
  if (ext) r.SkipSequenceExtensions(f);
  if (has_situation) d.situation = DecodeSituation(r);
  if (has_location) d.location = DecodeLocation(r);
  r.ExpectEnd("DENM");
  return d;
}

}  // namespace p2cws::v2x
