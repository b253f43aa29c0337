#include "v2x/cpm.h"

#include <cstdlib>

namespace p2cws::v2x {

namespace {

// DSRC Offset-B10 .. Offset-B16 bounds for the node-XY1 .. node-XY6 alternatives (cm).
constexpr int kXyBits[6] = {10, 11, 12, 13, 14, 16};
// NodeOffsetPointZ node-Z1 .. node-Z6 use the same six offsets.

int64_t OffsetLb(int bits) { return -(int64_t{1} << (bits - 1)); }
int64_t OffsetUb(int bits) { return (int64_t{1} << (bits - 1)) - 1; }

int SmallestOffset(int v1, int v2) {
  for (int i = 0; i < 6; ++i) {
    const int b = kXyBits[i];
    if (v1 >= OffsetLb(b) && v1 <= OffsetUb(b) && v2 >= OffsetLb(b) && v2 <= OffsetUb(b)) return i;
  }
  throw core::Error("EncodeCpm: offset point beyond +-327.67 m");
}

void EncodeOffsetPoint(BitWriter& w, const OffsetPoint& p) {
  w.WriteBool(p.z_cm.has_value());
  const int xy = SmallestOffset(p.x_cm, p.y_cm);
  w.WriteConstrained(xy, 0, 7, "nodeOffsetPointXY");  // 8 alternatives, no extension marker
  w.WriteConstrained(p.x_cm, OffsetLb(kXyBits[xy]), OffsetUb(kXyBits[xy]), "offset x");
  w.WriteConstrained(p.y_cm, OffsetLb(kXyBits[xy]), OffsetUb(kXyBits[xy]), "offset y");
  if (p.z_cm) {
    const int z = SmallestOffset(*p.z_cm, 0);
    w.WriteConstrained(z, 0, 5, "nodeOffsetPointZ");
    w.WriteConstrained(*p.z_cm, OffsetLb(kXyBits[z]), OffsetUb(kXyBits[z]), "offset z");
  }
}

OffsetPoint DecodeOffsetPoint(BitReader& r, const char* f) {
  OffsetPoint p;
  const bool has_z = r.ReadBool(f);
  const int xy = static_cast<int>(r.ReadConstrained(0, 7, f));
  if (xy >= 6) {
    // node-LatLon and regional are excluded by the CPM's WITH COMPONENTS constraint.
    throw UperError(UperFailure::kConstraint, std::string(f) + ": node-LatLon/regional offset");
  }
  p.x_cm = static_cast<int>(r.ReadConstrained(OffsetLb(kXyBits[xy]), OffsetUb(kXyBits[xy]), f));
  p.y_cm = static_cast<int>(r.ReadConstrained(OffsetLb(kXyBits[xy]), OffsetUb(kXyBits[xy]), f));
  if (has_z) {
    const int z = static_cast<int>(r.ReadConstrained(0, 5, f));
    p.z_cm = static_cast<int>(r.ReadConstrained(OffsetLb(kXyBits[z]), OffsetUb(kXyBits[z]), f));
  }
  return p;
}

void EncodeSensor(BitWriter& w, const SensorInformation& s) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(s.free_space_confidence.has_value());
  w.WriteConstrained(s.sensor_id, 0, 255, "sensorID");
  w.WriteConstrained(s.type, 0, 15, "sensorType");
  const DetectionArea& a = s.detection_area;
  w.WriteBool(false);                                 // DetectionArea CHOICE extension bit
  w.WriteConstrained(a.kind, 0, 5, "detectionArea");  // six root alternatives
  switch (a.kind) {
    case DetectionArea::kRadial:
      w.WriteBool(false);  // AreaRadial extension bit
      w.WriteBool(a.vertical_angle_start.has_value());
      w.WriteBool(a.vertical_angle_end.has_value());
      w.WriteBool(a.sensor_position_offset.has_value());
      w.WriteBool(a.sensor_height.has_value());
      w.WriteConstrained(a.range, 0, 10000, "range");
      w.WriteConstrained(a.horizontal_angle_start, 0, 3601, "horizontalOpeningAngleStart");
      w.WriteConstrained(a.horizontal_angle_end, 0, 3601, "horizontalOpeningAngleEnd");
      if (a.vertical_angle_start) w.WriteConstrained(*a.vertical_angle_start, 0, 3601, "vStart");
      if (a.vertical_angle_end) w.WriteConstrained(*a.vertical_angle_end, 0, 3601, "vEnd");
      if (a.sensor_position_offset) EncodeOffsetPoint(w, *a.sensor_position_offset);
      if (a.sensor_height) w.WriteConstrained(*a.sensor_height, -5000, 5000, "sensorHeight");
      break;
    case DetectionArea::kPolygon:
      w.WriteLengthExt(a.polygon.size(), 3, 16, "polyPointList");
      for (const OffsetPoint& p : a.polygon) EncodeOffsetPoint(w, p);
      break;
    case DetectionArea::kCircular:
      w.WriteBool(a.center.has_value());
      if (a.center) EncodeOffsetPoint(w, *a.center);
      w.WriteConstrained(a.radius, 0, 10000, "radius");
      break;
  }
  if (s.free_space_confidence) {
    w.WriteConstrained(*s.free_space_confidence, 0, 101, "freeSpaceConfidence");
  }
}

SensorInformation DecodeSensor(BitReader& r) {
  const char* f = "cpm.sensorInformation";
  const bool ext = r.ReadBool(f);
  const bool has_fs = r.ReadBool(f);
  SensorInformation s;
  s.sensor_id = static_cast<int>(r.ReadConstrained(0, 255, f));
  s.type = static_cast<int>(r.ReadConstrained(0, 15, f));
  if (r.ReadBool("cpm.detectionArea")) {
    throw UperError(UperFailure::kUnsupported, "cpm.detectionArea: extension alternative");
  }
  const int kind = static_cast<int>(r.ReadConstrained(0, 5, "cpm.detectionArea"));
  DetectionArea& a = s.detection_area;
  switch (kind) {
    case DetectionArea::kRadial: {
      a.kind = DetectionArea::kRadial;
      const bool aext = r.ReadBool(f);
      const bool vs = r.ReadBool(f), ve = r.ReadBool(f), off = r.ReadBool(f), h = r.ReadBool(f);
      a.range = static_cast<int>(r.ReadConstrained(0, 10000, "cpm.areaRadial.range"));
      a.horizontal_angle_start = static_cast<int>(r.ReadConstrained(0, 3601, f));
      a.horizontal_angle_end = static_cast<int>(r.ReadConstrained(0, 3601, f));
      if (vs) a.vertical_angle_start = static_cast<int>(r.ReadConstrained(0, 3601, f));
      if (ve) a.vertical_angle_end = static_cast<int>(r.ReadConstrained(0, 3601, f));
      if (off) a.sensor_position_offset = DecodeOffsetPoint(r, "cpm.sensorPositionOffset");
      if (h) a.sensor_height = static_cast<int>(r.ReadConstrained(-5000, 5000, f));
      if (aext) r.SkipSequenceExtensions(f);
      break;
    }
    case DetectionArea::kPolygon: {
      a.kind = DetectionArea::kPolygon;
      a.polygon.resize(r.ReadLengthExt(3, 16, "cpm.polyPointList"));
      for (OffsetPoint& p : a.polygon) p = DecodeOffsetPoint(r, "cpm.polyPointList");
      break;
    }
    case DetectionArea::kCircular: {
      a.kind = DetectionArea::kCircular;
      if (r.ReadBool(f)) a.center = DecodeOffsetPoint(r, "cpm.areaCircular.nodeCenterPoint");
      a.radius = static_cast<int>(r.ReadConstrained(0, 10000, "cpm.areaCircular.radius"));
      break;
    }
    default:
      throw UperError(UperFailure::kUnsupported,
                      "cpm.detectionArea: alternative " + std::to_string(kind) + " not supported");
  }
  if (has_fs) s.free_space_confidence = static_cast<int>(r.ReadConstrained(0, 101, f));
  if (ext) r.SkipSequenceExtensions(f);
  return s;
}

void EncodeDistance(BitWriter& w, const ObjectDistance& d) {
  w.WriteConstrained(d.value, -132768, 132767, "distanceValue");
  w.WriteConstrained(d.confidence, 0, 102, "distanceConfidence");
}
ObjectDistance DecodeDistance(BitReader& r, const char* f) {
  ObjectDistance d;
  d.value = static_cast<int>(r.ReadConstrained(-132768, 132767, f));
  d.confidence = static_cast<int>(r.ReadConstrained(0, 102, f));
  return d;
}
void EncodeSpeedExt(BitWriter& w, const SpeedExtended& s) {
  w.WriteConstrained(s.value, -16383, 16383, "speedValueExtended");
  w.WriteConstrained(s.confidence, 1, 127, "speedConfidence");
}
SpeedExtended DecodeSpeedExt(BitReader& r, const char* f) {
  SpeedExtended s;
  s.value = static_cast<int>(r.ReadConstrained(-16383, 16383, f));
  s.confidence = static_cast<int>(r.ReadConstrained(1, 127, f));
  return s;
}
void EncodeDimension(BitWriter& w, const ObjectDimension& d) {
  w.WriteConstrained(d.value, 0, 1023, "objectDimensionValue");
  w.WriteConstrained(d.confidence, 0, 102, "objectDimensionConfidence");
}
ObjectDimension DecodeDimension(BitReader& r, const char* f) {
  ObjectDimension d;
  d.value = static_cast<int>(r.ReadConstrained(0, 1023, f));
  d.confidence = static_cast<int>(r.ReadConstrained(0, 102, f));
  return d;
}

void EncodeObject(BitWriter& w, const CpmPerceivedObject& o) {
  w.WriteBool(false);  // extension bit
  // Sixteen presence bits, in component order (OPTIONAL and DEFAULT components, X.691 19.2).
  w.WriteBool(!o.sensor_id_list.empty());
  w.WriteBool(o.object_age_ms.has_value());
  w.WriteBool(o.object_confidence != 0);  // DEFAULT 0
  w.WriteBool(o.z_distance.has_value());
  w.WriteBool(o.z_speed.has_value());
  w.WriteBool(o.x_acceleration.has_value());
  w.WriteBool(o.y_acceleration.has_value());
  w.WriteBool(o.z_acceleration.has_value());
  w.WriteBool(o.yaw_angle.has_value());
  w.WriteBool(o.planar_object_dimension1.has_value());
  w.WriteBool(o.planar_object_dimension2.has_value());
  w.WriteBool(o.vertical_object_dimension.has_value());
  w.WriteBool(o.object_ref_point != 0);  // DEFAULT 0
  w.WriteBool(o.dynamic_status.has_value());
  w.WriteBool(!o.classification.empty());
  w.WriteBool(o.matched_position.has_value());
  w.WriteConstrained(o.object_id, 0, 255, "objectID");
  if (!o.sensor_id_list.empty()) {
    w.WriteLengthExt(o.sensor_id_list.size(), 1, 128, "sensorIDList");
    for (int id : o.sensor_id_list) w.WriteConstrained(id, 0, 255, "sensorID");
  }
  w.WriteConstrained(o.time_of_measurement_ms, -1500, 1500, "timeOfMeasurement");
  if (o.object_age_ms) w.WriteConstrained(*o.object_age_ms, 0, 1500, "objectAge");
  if (o.object_confidence != 0) {
    w.WriteConstrained(o.object_confidence, 0, 101, "objectConfidence");
  }
  EncodeDistance(w, o.x_distance);
  EncodeDistance(w, o.y_distance);
  if (o.z_distance) EncodeDistance(w, *o.z_distance);
  EncodeSpeedExt(w, o.x_speed);
  EncodeSpeedExt(w, o.y_speed);
  if (o.z_speed) EncodeSpeedExt(w, *o.z_speed);
  if (o.x_acceleration) EncodeAcceleration(w, *o.x_acceleration);
  if (o.y_acceleration) EncodeAcceleration(w, *o.y_acceleration);
  if (o.z_acceleration) EncodeAcceleration(w, *o.z_acceleration);
  if (o.yaw_angle) {
    w.WriteConstrained(o.yaw_angle->value, 0, 3601, "yawAngle");
    w.WriteConstrained(o.yaw_angle->confidence, 1, 127, "yawAngleConfidence");
  }
  if (o.planar_object_dimension1) EncodeDimension(w, *o.planar_object_dimension1);
  if (o.planar_object_dimension2) EncodeDimension(w, *o.planar_object_dimension2);
  if (o.vertical_object_dimension) EncodeDimension(w, *o.vertical_object_dimension);
  if (o.object_ref_point != 0) w.WriteConstrained(o.object_ref_point, 0, 8, "objectRefPoint");
  if (o.dynamic_status) w.WriteConstrained(*o.dynamic_status, 0, 2, "dynamicStatus");
  if (!o.classification.empty()) {
    w.WriteLength(o.classification.size(), 1, 8, "classification");
    for (const ObjectClass& c : o.classification) {
      w.WriteConstrained(c.confidence, 0, 101, "classConfidence");
      w.WriteConstrained(c.kind, 0, 3, "class");
      // Subclass SEQUENCE {type DEFAULT 0, confidence DEFAULT 0}.
      w.WriteBool(c.subclass_type != 0);
      w.WriteBool(c.subclass_confidence != 0);
      if (c.subclass_type != 0) w.WriteConstrained(c.subclass_type, 0, 255, "subclassType");
      if (c.subclass_confidence != 0) {
        w.WriteConstrained(c.subclass_confidence, 0, 101, "subclassConfidence");
      }
    }
  }
  if (o.matched_position) {
    const MatchedPosition& m = *o.matched_position;
    w.WriteBool(false);  // extension bit
    w.WriteBool(m.lane_id.has_value());
    w.WriteBool(m.longitudinal_lane_position.has_value());
    if (m.lane_id) w.WriteConstrained(*m.lane_id, 0, 255, "laneID");
    if (m.longitudinal_lane_position) {
      w.WriteConstrained(*m.longitudinal_lane_position, 0, 32767, "longitudinalLanePosition");
      w.WriteConstrained(m.longitudinal_lane_position_confidence, 0, 102, "lanePositionConf");
    }
  }
}

CpmPerceivedObject DecodeObject(BitReader& r) {
  const char* f = "cpm.perceivedObject";
  const bool ext = r.ReadBool(f);
  bool opt[16];
  for (bool& b : opt) b = r.ReadBool(f);
  CpmPerceivedObject o;
  o.object_id = static_cast<int>(r.ReadConstrained(0, 255, "cpm.perceivedObject.objectID"));
  if (opt[0]) {
    o.sensor_id_list.resize(r.ReadLengthExt(1, 128, "cpm.perceivedObject.sensorIDList"));
    for (int& id : o.sensor_id_list) id = static_cast<int>(r.ReadConstrained(0, 255, f));
  }
  o.time_of_measurement_ms =
      static_cast<int>(r.ReadConstrained(-1500, 1500, "cpm.perceivedObject.timeOfMeasurement"));
  if (opt[1]) o.object_age_ms = static_cast<int>(r.ReadConstrained(0, 1500, f));
  if (opt[2]) o.object_confidence = static_cast<int>(r.ReadConstrained(0, 101, f));
  o.x_distance = DecodeDistance(r, "cpm.perceivedObject.xDistance");
  o.y_distance = DecodeDistance(r, "cpm.perceivedObject.yDistance");
  if (opt[3]) o.z_distance = DecodeDistance(r, "cpm.perceivedObject.zDistance");
  o.x_speed = DecodeSpeedExt(r, "cpm.perceivedObject.xSpeed");
  o.y_speed = DecodeSpeedExt(r, "cpm.perceivedObject.ySpeed");
  if (opt[4]) o.z_speed = DecodeSpeedExt(r, "cpm.perceivedObject.zSpeed");
  if (opt[5]) o.x_acceleration = DecodeAcceleration(r, "cpm.perceivedObject.xAcceleration");
  if (opt[6]) o.y_acceleration = DecodeAcceleration(r, "cpm.perceivedObject.yAcceleration");
  if (opt[7]) o.z_acceleration = DecodeAcceleration(r, "cpm.perceivedObject.zAcceleration");
  if (opt[8]) {
    CartesianAngle a;
    a.value = static_cast<int>(r.ReadConstrained(0, 3601, "cpm.perceivedObject.yawAngle"));
    a.confidence = static_cast<int>(r.ReadConstrained(1, 127, "cpm.perceivedObject.yawAngle"));
    o.yaw_angle = a;
  }
  if (opt[9]) o.planar_object_dimension1 = DecodeDimension(r, "cpm.planarObjectDimension1");
  if (opt[10]) o.planar_object_dimension2 = DecodeDimension(r, "cpm.planarObjectDimension2");
  if (opt[11]) o.vertical_object_dimension = DecodeDimension(r, "cpm.verticalObjectDimension");
  if (opt[12]) o.object_ref_point = static_cast<int>(r.ReadConstrained(0, 8, f));
  if (opt[13]) o.dynamic_status = static_cast<int>(r.ReadConstrained(0, 2, f));
  if (opt[14]) {
    o.classification.resize(r.ReadLength(1, 8, "cpm.perceivedObject.classification"));
    for (ObjectClass& c : o.classification) {
      c.confidence = static_cast<int>(r.ReadConstrained(0, 101, "cpm.objectClass.confidence"));
      c.kind = static_cast<ObjectClass::Kind>(r.ReadConstrained(0, 3, "cpm.objectClass.class"));
      const bool has_type = r.ReadBool(f), has_conf = r.ReadBool(f);
      if (has_type) c.subclass_type = static_cast<int>(r.ReadConstrained(0, 255, f));
      if (has_conf) c.subclass_confidence = static_cast<int>(r.ReadConstrained(0, 101, f));
    }
  }
  if (opt[15]) {
    MatchedPosition m;
    const bool mext = r.ReadBool(f);
    const bool has_lane = r.ReadBool(f), has_lon = r.ReadBool(f);
    if (has_lane) m.lane_id = static_cast<int>(r.ReadConstrained(0, 255, f));
    if (has_lon) {
      m.longitudinal_lane_position = static_cast<int>(r.ReadConstrained(0, 32767, f));
      m.longitudinal_lane_position_confidence = static_cast<int>(r.ReadConstrained(0, 102, f));
    }
    if (mext) r.SkipSequenceExtensions(f);
    o.matched_position = m;
  }
  if (ext) r.SkipSequenceExtensions(f);
  return o;
}

}  // namespace

std::vector<uint8_t> EncodeCpm(const Cpm& c) {
  if (c.total_segments.has_value() != c.this_segment.has_value()) {
    throw core::Error("EncodeCpm: segment info needs both totalMsgSegments and thisSegmentNum");
  }
  if (c.intersection_region && !c.intersection_id) {
    throw core::Error("EncodeCpm: intersection region without an intersection id");
  }
  BitWriter w;
  EncodeItsPduHeader(w, c.header);
  w.WriteConstrained(c.generation_delta_time, 0, 65535, "generationDeltaTime");
  // CpmParameters: extension bit, four presence bits (stationData, sensorInformation,
  // perceivedObjects, freeSpaceAddendum).
  w.WriteBool(false);
  w.WriteBool(c.intersection_id.has_value());
  w.WriteBool(!c.sensors.empty());
  w.WriteBool(!c.perceived_objects.empty());
  w.WriteBool(false);
  // CpmManagementContainer: extension bit, one presence bit (segment info).
  w.WriteBool(false);
  w.WriteBool(c.total_segments.has_value());
  w.WriteConstrained(c.station_type, 0, 255, "stationType");
  if (c.total_segments) {
    w.WriteConstrained(*c.total_segments, 1, 127, "totalMsgSegments");
    w.WriteConstrained(*c.this_segment, 1, 127, "thisSegmentNum");
  }
  EncodeReferencePosition(w, c.reference_position);
  if (c.intersection_id) {
    w.WriteBool(false);  // StationDataContainer CHOICE extension bit
    w.WriteBits(1, 1);   // originatingRSUContainer (index 1 of 2)
    w.WriteBool(false);  // OriginatingRSUContainer CHOICE extension bit
    w.WriteBits(0, 1);   // intersectionReferenceId (index 0 of 2)
    // IntersectionReferenceID: region OPTIONAL, id.
    w.WriteBool(c.intersection_region.has_value());
    if (c.intersection_region) w.WriteConstrained(*c.intersection_region, 0, 65535, "region");
    w.WriteConstrained(*c.intersection_id, 0, 65535, "intersectionID");
  }
  if (!c.sensors.empty()) {
    w.WriteLengthExt(c.sensors.size(), 1, kCpmMaxSensors, "sensorInformationContainer");
    for (const SensorInformation& s : c.sensors) EncodeSensor(w, s);
  }
  if (!c.perceived_objects.empty()) {
    w.WriteLengthExt(c.perceived_objects.size(), 1, kCpmMaxObjects, "perceivedObjectContainer");
    for (const CpmPerceivedObject& o : c.perceived_objects) EncodeObject(w, o);
  }
  w.WriteConstrained(c.number_of_perceived_objects, 0, 255, "numberOfPerceivedObjects");
  return w.Finish();
}

Cpm DecodeCpm(const uint8_t* data, size_t size) {
  BitReader r(data, size);
  Cpm c;
  c.header = DecodeItsPduHeader(r);
  c.generation_delta_time =
      static_cast<uint16_t>(r.ReadConstrained(0, 65535, "cpm.generationDeltaTime"));
  const char* f = "cpm.cpmParameters";
  const bool ext = r.ReadBool(f);
  const bool has_station = r.ReadBool(f), has_sensors = r.ReadBool(f);
  const bool has_objects = r.ReadBool(f), has_free = r.ReadBool(f);
  const char* m = "cpm.managementContainer";
  const bool mext = r.ReadBool(m);
  const bool has_segment = r.ReadBool(m);
  c.station_type = static_cast<int>(r.ReadConstrained(0, 255, "cpm.stationType"));
  if (has_segment) {
    c.total_segments = static_cast<int>(r.ReadConstrained(1, 127, "cpm.totalMsgSegments"));
    c.this_segment = static_cast<int>(r.ReadConstrained(1, 127, "cpm.thisSegmentNum"));
  }
  c.reference_position = DecodeReferencePosition(r, "cpm.referencePosition");
  if (mext) r.SkipSequenceExtensions(m);
  if (has_station) {
    const char* s = "cpm.stationDataContainer";
    if (r.ReadBool(s) || r.ReadBits(1, s) != 1 || r.ReadBool(s) || r.ReadBits(1, s) != 0) {
      throw UperError(UperFailure::kUnsupported,
                      "cpm.stationDataContainer: only originatingRSUContainer/intersection");
    }
    const bool has_region = r.ReadBool(s);
    if (has_region) c.intersection_region = static_cast<int>(r.ReadConstrained(0, 65535, s));
    c.intersection_id = static_cast<int>(r.ReadConstrained(0, 65535, s));
  }
  if (has_sensors) {
    c.sensors.resize(r.ReadLengthExt(1, kCpmMaxSensors, "cpm.sensorInformationContainer"));
    for (SensorInformation& s : c.sensors) s = DecodeSensor(r);
  }
  if (has_objects) {
    c.perceived_objects.resize(r.ReadLengthExt(1, kCpmMaxObjects, "cpm.perceivedObjectContainer"));
    for (CpmPerceivedObject& o : c.perceived_objects) o = DecodeObject(r);
  }
  if (has_free) {
    throw UperError(UperFailure::kUnsupported, "cpm.freeSpaceAddendumContainer not supported");
  }
  c.number_of_perceived_objects =
      static_cast<int>(r.ReadConstrained(0, 255, "cpm.numberOfPerceivedObjects"));
  if (ext) r.SkipSequenceExtensions(f);
  r.ExpectEnd("CPM");
  return c;
}

}  // namespace p2cws::v2x
