#include "v2x/its_container.h"

#include "v2x/its_time.h"

namespace p2cws::v2x {

void EncodeItsPduHeader(BitWriter& w, const ItsPduHeader& h) {
  w.WriteConstrained(h.protocol_version, 0, 255, "header.protocolVersion");
  w.WriteConstrained(h.message_id, 0, 255, "header.messageID");
  w.WriteConstrained(h.station_id, 0, 4294967295LL, "header.stationID");
}

ItsPduHeader DecodeItsPduHeader(BitReader& r) {
  ItsPduHeader h;
  h.protocol_version = static_cast<uint8_t>(r.ReadConstrained(0, 255, "header.protocolVersion"));
  h.message_id = static_cast<uint8_t>(r.ReadConstrained(0, 255, "header.messageID"));
  h.station_id = static_cast<uint32_t>(r.ReadConstrained(0, 4294967295LL, "header.stationID"));
  return h;
}

void EncodeReferencePosition(BitWriter& w, const ReferencePosition& p) {
  // SEQUENCE without extension marker or optional components: the fields back to back.
  w.WriteConstrained(p.latitude, -900000000, 900000001, "latitude");              // 31 bits
  w.WriteConstrained(p.longitude, -1800000000, 1800000001, "longitude");          // 32 bits
  w.WriteConstrained(p.semi_major_confidence, 0, 4095, "semiMajorConfidence");    // 12 bits
  w.WriteConstrained(p.semi_minor_confidence, 0, 4095, "semiMinorConfidence");    // 12 bits
  w.WriteConstrained(p.semi_major_orientation, 0, 3601, "semiMajorOrientation");  // 12 bits
  w.WriteConstrained(p.altitude, -100000, 800001, "altitudeValue");               // 20 bits
  w.WriteEnum(p.altitude_confidence, 16, false, "altitudeConfidence");            // 4 bits
}

ReferencePosition DecodeReferencePosition(BitReader& r, const char* field) {
  ReferencePosition p;
  p.latitude = static_cast<int32_t>(r.ReadConstrained(-900000000, 900000001, field));
  p.longitude = static_cast<int32_t>(r.ReadConstrained(-1800000000, 1800000001, field));
  p.semi_major_confidence = static_cast<int>(r.ReadConstrained(0, 4095, field));
  p.semi_minor_confidence = static_cast<int>(r.ReadConstrained(0, 4095, field));
  p.semi_major_orientation = static_cast<int>(r.ReadConstrained(0, 3601, field));
  p.altitude = static_cast<int>(r.ReadConstrained(-100000, 800001, field));
  p.altitude_confidence = r.ReadEnum(16, false, field);
  return p;
}

void EncodeHeading(BitWriter& w, const Heading& h) {
  w.WriteConstrained(h.value, 0, 3601, "headingValue");
  w.WriteConstrained(h.confidence, 1, 127, "headingConfidence");
}

Heading DecodeHeading(BitReader& r, const char* field) {
  Heading h;
  h.value = static_cast<int>(r.ReadConstrained(0, 3601, field));
  h.confidence = static_cast<int>(r.ReadConstrained(1, 127, field));
  return h;
}

void EncodeSpeed(BitWriter& w, const Speed& s) {
  w.WriteConstrained(s.value, 0, 16383, "speedValue");
  w.WriteConstrained(s.confidence, 1, 127, "speedConfidence");
}

Speed DecodeSpeed(BitReader& r, const char* field) {
  Speed s;
  s.value = static_cast<int>(r.ReadConstrained(0, 16383, field));
  s.confidence = static_cast<int>(r.ReadConstrained(1, 127, field));
  return s;
}

void EncodeAcceleration(BitWriter& w, const Acceleration& a) {
  w.WriteConstrained(a.value, -160, 161, "accelerationValue");
  w.WriteConstrained(a.confidence, 0, 102, "accelerationConfidence");
}

Acceleration DecodeAcceleration(BitReader& r, const char* field) {
  Acceleration a;
  a.value = static_cast<int>(r.ReadConstrained(-160, 161, field));
  a.confidence = static_cast<int>(r.ReadConstrained(0, 102, field));
  return a;
}

void EncodeCauseCode(BitWriter& w, const CauseCode& c) {
  w.WriteBool(false);  // extension bit: no additions
  w.WriteConstrained(c.cause, 0, 255, "causeCode");
  w.WriteConstrained(c.sub_cause, 0, 255, "subCauseCode");
}

CauseCode DecodeCauseCode(BitReader& r, const char* field) {
  const bool ext = r.ReadBool(field);
  CauseCode c;
  c.cause = static_cast<uint8_t>(r.ReadConstrained(0, 255, field));
  c.sub_cause = static_cast<uint8_t>(r.ReadConstrained(0, 255, field));
  if (ext) r.SkipSequenceExtensions(field);
  return c;
}

void EncodePathHistory(BitWriter& w, const PathHistory& p) {
  w.WriteLength(p.size(), 0, kPathHistoryMax, "pathHistory");
  for (const PathPoint& pt : p) {
    w.WriteBool(pt.path_delta_time != 0);  // optional pathDeltaTime present
    w.WriteConstrained(pt.delta_latitude, -131071, 131072, "deltaLatitude");
    w.WriteConstrained(pt.delta_longitude, -131071, 131072, "deltaLongitude");
    w.WriteConstrained(pt.delta_altitude, -12700, 12800, "deltaAltitude");
    if (pt.path_delta_time != 0) {
      w.WriteConstrainedExt(pt.path_delta_time, 1, 65535, "pathDeltaTime");
    }
  }
}

PathHistory DecodePathHistory(BitReader& r, const char* field) {
  const size_t n = r.ReadLength(0, kPathHistoryMax, field);
  PathHistory p(n);
  for (PathPoint& pt : p) {
    const bool has_time = r.ReadBool(field);
    pt.delta_latitude = static_cast<int>(r.ReadConstrained(-131071, 131072, field));
    pt.delta_longitude = static_cast<int>(r.ReadConstrained(-131071, 131072, field));
    pt.delta_altitude = static_cast<int>(r.ReadConstrained(-12700, 12800, field));
    if (has_time) {
      bool in_root = true;
      const int64_t t = r.ReadConstrainedExt(1, 65535, field, &in_root);
      // An extension value beyond the root is legal but carries nothing we use: keep the root's
      // maximum so the point stays "older than the root can say".
      pt.path_delta_time = in_root ? static_cast<int>(t) : 65535;
    }
  }
  return p;
}

void EncodeTimestampIts(BitWriter& w, int64_t its_ms, const char* field) {
  w.WriteConstrained(its_ms, 0, kTimestampItsMax, field);  // 42 bits
}

int64_t DecodeTimestampIts(BitReader& r, const char* field) {
  return r.ReadConstrained(0, kTimestampItsMax, field);
}

}  // namespace p2cws::v2x
