#include "v2x/mapem.h"

namespace p2cws::v2x {

namespace {

// ---- shared DSRC pieces -------------------------------------------------------------------------

[[noreturn]] void Unsupported(const std::string& what) {
  throw UperError(UperFailure::kUnsupported, what + ": not supported");
}

// A fixed-size BIT STRING (SIZE(n)), n <= 16: the bits back to back, named bit 0 first (X.691
// 16.9). Bit i of `mask` is named bit i.
void WriteBitString(BitWriter& w, uint32_t mask, int n, const char* field) {
  if (n < 32 && (mask >> n) != 0) {
    throw core::Error("UPER encode: " + std::string(field) + ": bits beyond SIZE(" +
                      std::to_string(n) + ")");
  }
  for (int i = 0; i < n; ++i) w.WriteBool(((mask >> i) & 1u) != 0);
}
uint32_t ReadBitString(BitReader& r, int n, const char* field) {
  uint32_t mask = 0;
  for (int i = 0; i < n; ++i) {
    if (r.ReadBool(field)) mask |= 1u << i;
  }
  return mask;
}

// DescriptiveName ::= IA5String (SIZE(1..63)): length in 6 bits, 7 bits per character (X.691
// 30.5.3, no permitted-alphabet constraint).
void WriteName(BitWriter& w, const std::string& s, const char* field) {
  w.WriteLength(s.size(), 1, 63, field);
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u > 127) throw core::Error("UPER encode: " + std::string(field) + ": not IA5 (ASCII)");
    w.WriteBits(u, 7);
  }
}
std::string ReadName(BitReader& r, const char* field) {
  const size_t n = r.ReadLength(1, 63, field);
  std::string s(n, ' ');
  for (char& c : s) c = static_cast<char>(r.ReadBits(7, field));
  return s;
}

void WriteRef(BitWriter& w, const IntersectionReferenceId& id) {
  w.WriteBool(id.region.has_value());
  if (id.region) w.WriteConstrained(*id.region, 0, 65535, "RoadRegulatorID");
  w.WriteConstrained(id.id, 0, 65535, "IntersectionID");
}
IntersectionReferenceId ReadRef(BitReader& r, const char* field) {
  IntersectionReferenceId id;
  if (r.ReadBool(field)) id.region = static_cast<int>(r.ReadConstrained(0, 65535, field));
  id.id = static_cast<int>(r.ReadConstrained(0, 65535, field));
  return id;
}

// A root value of an extensible ENUMERATED; extension values are refused.
int ReadEnumRoot(BitReader& r, int root_count, const char* field) {
  const int v = r.ReadEnum(root_count, true, field);
  if (v < 0) Unsupported(std::string(field) + ": enumeration extension value");
  return v;
}

// RegionalExtension ::= SEQUENCE {regionId RegionId (0..255), regExtValue <open type>}: the
// value is an open type (X.691 11.2, a length and the octets), so an extension we do not know
// (addGrpC, ...) is skipped whole. `SEQUENCE (SIZE(1..4)) OF RegionalExtension` is the list form.
void SkipRegional(BitReader& r, const char* field) {
  r.ReadConstrained(0, 255, field);
  r.SkipOpenType(field);
}
void SkipRegionalList(BitReader& r, const char* field) {
  const size_t n = r.ReadLength(1, 4, field);
  for (size_t i = 0; i < n; ++i) SkipRegional(r, field);
}

// ---- MapData ------------------------------------------------------------------------------------

constexpr int kXyBits[6] = {10, 11, 12, 13, 14, 16};  // node-XY1..6: Offset-B10 .. Offset-B16
int64_t OffsetLb(int bits) { return -(int64_t{1} << (bits - 1)); }
int64_t OffsetUb(int bits) { return (int64_t{1} << (bits - 1)) - 1; }

void WriteEnumList(BitWriter& w, const std::vector<int>& v, int roots, const char* field) {
  w.WriteLength(v.size(), 1, 8, field);
  for (int e : v) w.WriteEnum(e, roots, true, field);
}
std::vector<int> ReadEnumList(BitReader& r, int roots, const char* field) {
  std::vector<int> v(r.ReadLength(1, 8, field));
  for (int& e : v) e = ReadEnumRoot(r, roots, field);
  return v;
}
constexpr int kNodeAttributeRoots = 12;     // NodeAttributeXY: reserved .. hydrantPresent
constexpr int kSegmentAttributeRoots = 38;  // SegmentAttributeXY: reserved .. unEvenPavement...

void WriteNode(BitWriter& w, const NodeXY& n) {
  w.WriteBool(false);  // NodeXY extension bit
  w.WriteBool(n.has_attributes);
  int alt = -1;
  for (int i = 0; i < 6 && alt < 0; ++i) {
    const int b = kXyBits[i];
    if (n.x_cm >= OffsetLb(b) && n.x_cm <= OffsetUb(b) && n.y_cm >= OffsetLb(b) &&
        n.y_cm <= OffsetUb(b)) {
      alt = i;
    }
  }
  if (alt < 0) throw core::Error("EncodeMapem: node offset beyond +-327.67 m");
  w.WriteConstrained(alt, 0, 7, "NodeOffsetPointXY");  // 8 alternatives, no extension marker
  w.WriteConstrained(n.x_cm, OffsetLb(kXyBits[alt]), OffsetUb(kXyBits[alt]), "node x");
  w.WriteConstrained(n.y_cm, OffsetLb(kXyBits[alt]), OffsetUb(kXyBits[alt]), "node y");
  if (!n.has_attributes) return;
  // NodeAttributeSetXY: extension bit, seven presence bits (data and regional never sent).
  w.WriteBool(false);
  w.WriteBool(!n.local_node.empty());
  w.WriteBool(!n.disabled.empty());
  w.WriteBool(!n.enabled.empty());
  w.WriteBool(false);
  w.WriteBool(n.d_width_cm.has_value());
  w.WriteBool(n.d_elevation_cm.has_value());
  w.WriteBool(false);
  if (!n.local_node.empty()) WriteEnumList(w, n.local_node, kNodeAttributeRoots, "localNode");
  if (!n.disabled.empty()) WriteEnumList(w, n.disabled, kSegmentAttributeRoots, "disabled");
  if (!n.enabled.empty()) WriteEnumList(w, n.enabled, kSegmentAttributeRoots, "enabled");
  if (n.d_width_cm) w.WriteConstrained(*n.d_width_cm, -512, 511, "dWidth");
  if (n.d_elevation_cm) w.WriteConstrained(*n.d_elevation_cm, -512, 511, "dElevation");
}

NodeXY ReadNode(BitReader& r) {
  const char* f = "mapem.nodeXY";
  NodeXY n;
  const bool ext = r.ReadBool(f);
  n.has_attributes = r.ReadBool(f);
  const int alt = static_cast<int>(r.ReadConstrained(0, 7, "mapem.nodeXY.delta"));
  if (alt >= 6) Unsupported(alt == 6 ? "mapem.nodeXY.delta node-LatLon" : "mapem.nodeXY.regional");
  n.x_cm = static_cast<int>(r.ReadConstrained(OffsetLb(kXyBits[alt]), OffsetUb(kXyBits[alt]), f));
  n.y_cm = static_cast<int>(r.ReadConstrained(OffsetLb(kXyBits[alt]), OffsetUb(kXyBits[alt]), f));
  if (n.has_attributes) {
    const char* a = "mapem.nodeAttributeSetXY";
    const bool aext = r.ReadBool(a);
    bool opt[7];
    for (bool& b : opt) b = r.ReadBool(a);
    if (opt[3]) Unsupported("mapem.nodeAttributeSetXY.data");
    if (opt[0]) n.local_node = ReadEnumList(r, kNodeAttributeRoots, "mapem.localNode");
    if (opt[1]) n.disabled = ReadEnumList(r, kSegmentAttributeRoots, "mapem.disabled");
    if (opt[2]) n.enabled = ReadEnumList(r, kSegmentAttributeRoots, "mapem.enabled");
    if (opt[4]) n.d_width_cm = static_cast<int>(r.ReadConstrained(-512, 511, "mapem.dWidth"));
    if (opt[5]) n.d_elevation_cm = static_cast<int>(r.ReadConstrained(-512, 511, a));
    if (opt[6]) SkipRegionalList(r, "mapem.nodeAttributeSetXY.regional");
    if (aext) r.SkipSequenceExtensions(a);
  }
  if (ext) r.SkipSequenceExtensions(f);
  return n;
}

// OffsetXaxis / OffsetYaxis CHOICE {small DrivenLineOffsetSm, large DrivenLineOffsetLg}.
void WriteDrivenOffset(BitWriter& w, int v, const char* field) {
  const bool small = v >= -2047 && v <= 2047;
  w.WriteBits(small ? 0 : 1, 1);
  if (small) {
    w.WriteConstrained(v, -2047, 2047, field);
  } else {
    w.WriteConstrained(v, -32767, 32767, field);
  }
}
int ReadDrivenOffset(BitReader& r, const char* field) {
  if (r.ReadBits(1, field) == 0) return static_cast<int>(r.ReadConstrained(-2047, 2047, field));
  return static_cast<int>(r.ReadConstrained(-32767, 32767, field));
}

void WriteComputed(BitWriter& w, const ComputedLane& c) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(c.rotate_xy.has_value());
  w.WriteBool(c.scale_x.has_value());
  w.WriteBool(c.scale_y.has_value());
  w.WriteBool(false);  // regional
  w.WriteConstrained(c.reference_lane_id, 0, 255, "referenceLaneId");
  WriteDrivenOffset(w, c.offset_x_cm, "offsetXaxis");
  WriteDrivenOffset(w, c.offset_y_cm, "offsetYaxis");
  if (c.rotate_xy) w.WriteConstrained(*c.rotate_xy, 0, 28800, "rotateXY");
  if (c.scale_x) w.WriteConstrained(*c.scale_x, -2048, 2047, "scaleXaxis");
  if (c.scale_y) w.WriteConstrained(*c.scale_y, -2048, 2047, "scaleYaxis");
}
ComputedLane ReadComputed(BitReader& r) {
  const char* f = "mapem.computedLane";
  ComputedLane c;
  const bool ext = r.ReadBool(f);
  const bool rot = r.ReadBool(f), sx = r.ReadBool(f), sy = r.ReadBool(f);
  const bool regional = r.ReadBool(f);
  c.reference_lane_id = static_cast<int>(r.ReadConstrained(0, 255, f));
  c.offset_x_cm = ReadDrivenOffset(r, "mapem.computedLane.offsetXaxis");
  c.offset_y_cm = ReadDrivenOffset(r, "mapem.computedLane.offsetYaxis");
  if (rot) c.rotate_xy = static_cast<int>(r.ReadConstrained(0, 28800, f));
  if (sx) c.scale_x = static_cast<int>(r.ReadConstrained(-2048, 2047, f));
  if (sy) c.scale_y = static_cast<int>(r.ReadConstrained(-2048, 2047, f));
  if (regional) SkipRegionalList(r, "mapem.computedLane.regional");
  if (ext) r.SkipSequenceExtensions(f);
  return c;
}

void WriteConnection(BitWriter& w, const Connection& c) {
  // Connection: no extension marker, four presence bits; ConnectingLane: one presence bit.
  w.WriteBool(c.remote_intersection.has_value());
  w.WriteBool(c.signal_group.has_value());
  w.WriteBool(c.user_class.has_value());
  w.WriteBool(c.connection_id.has_value());
  w.WriteBool(c.maneuver.has_value());
  w.WriteConstrained(c.lane, 0, 255, "connectingLane.lane");
  if (c.maneuver) WriteBitString(w, *c.maneuver, 12, "connectingLane.maneuver");
  if (c.remote_intersection) WriteRef(w, *c.remote_intersection);
  if (c.signal_group) w.WriteConstrained(*c.signal_group, 0, 255, "signalGroup");
  if (c.user_class) w.WriteConstrained(*c.user_class, 0, 255, "userClass");
  if (c.connection_id) w.WriteConstrained(*c.connection_id, 0, 255, "connectionID");
}
Connection ReadConnection(BitReader& r) {
  const char* f = "mapem.connection";
  Connection c;
  const bool remote = r.ReadBool(f), sg = r.ReadBool(f), uc = r.ReadBool(f), cid = r.ReadBool(f);
  const bool man = r.ReadBool(f);
  c.lane = static_cast<int>(r.ReadConstrained(0, 255, "mapem.connectingLane.lane"));
  if (man) c.maneuver = static_cast<uint16_t>(ReadBitString(r, 12, "mapem.connectingLane"));
  if (remote) c.remote_intersection = ReadRef(r, "mapem.remoteIntersection");
  if (sg) c.signal_group = static_cast<int>(r.ReadConstrained(0, 255, "mapem.signalGroup"));
  if (uc) c.user_class = static_cast<int>(r.ReadConstrained(0, 255, f));
  if (cid) c.connection_id = static_cast<int>(r.ReadConstrained(0, 255, f));
  return c;
}

void WriteLaneAttributes(BitWriter& w, const LaneAttributes& a) {
  w.WriteBool(false);  // regional (LaneAttributes has no extension marker)
  WriteBitString(w, a.directional_use, 2, "directionalUse");
  WriteBitString(w, a.shared_with, 10, "sharedWith");
  w.WriteBool(false);  // LaneTypeAttributes CHOICE extension bit
  w.WriteConstrained(static_cast<int>(a.type), 0, 7, "laneType");
  if (a.type == LaneType::kVehicle) {
    w.WriteBool(false);  // SIZE(8, ...): in the root
    WriteBitString(w, a.type_bits, 8, "laneAttributes-Vehicle");
  } else {
    WriteBitString(w, a.type_bits, 16, "laneAttributes");
  }
}
LaneAttributes ReadLaneAttributes(BitReader& r) {
  const char* f = "mapem.laneAttributes";
  LaneAttributes a;
  const bool regional = r.ReadBool(f);
  a.directional_use = static_cast<uint8_t>(ReadBitString(r, 2, "mapem.directionalUse"));
  a.shared_with = static_cast<uint16_t>(ReadBitString(r, 10, "mapem.sharedWith"));
  if (r.ReadBool("mapem.laneType")) Unsupported("mapem.laneType: extension alternative");
  a.type = static_cast<LaneType>(r.ReadConstrained(0, 7, "mapem.laneType"));
  if (a.type == LaneType::kVehicle) {
    if (r.ReadBool(f)) Unsupported("mapem.laneAttributes-Vehicle: extended size");
    a.type_bits = static_cast<uint16_t>(ReadBitString(r, 8, f));
  } else {
    a.type_bits = static_cast<uint16_t>(ReadBitString(r, 16, f));
  }
  if (regional) SkipRegional(r, "mapem.laneAttributes.regional");
  return a;
}

void WriteLane(BitWriter& w, const GenericLane& l) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(l.name.has_value());
  w.WriteBool(l.ingress_approach.has_value());
  w.WriteBool(l.egress_approach.has_value());
  w.WriteBool(l.maneuvers.has_value());
  w.WriteBool(!l.connects_to.empty());
  w.WriteBool(!l.overlays.empty());
  w.WriteBool(false);  // regional
  w.WriteConstrained(l.lane_id, 0, 255, "laneID");
  if (l.name) WriteName(w, *l.name, "lane name");
  if (l.ingress_approach) w.WriteConstrained(*l.ingress_approach, 0, 15, "ingressApproach");
  if (l.egress_approach) w.WriteConstrained(*l.egress_approach, 0, 15, "egressApproach");
  WriteLaneAttributes(w, l.attributes);
  if (l.maneuvers) WriteBitString(w, *l.maneuvers, 12, "maneuvers");
  w.WriteBool(false);  // NodeListXY CHOICE extension bit
  if (l.computed) {
    w.WriteBits(1, 1);
    WriteComputed(w, *l.computed);
  } else {
    w.WriteBits(0, 1);
    w.WriteLength(l.nodes.size(), 2, 63, "NodeSetXY");
    for (const NodeXY& n : l.nodes) WriteNode(w, n);
  }
  if (!l.connects_to.empty()) {
    w.WriteLength(l.connects_to.size(), 1, 16, "connectsTo");
    for (const Connection& c : l.connects_to) WriteConnection(w, c);
  }
  if (!l.overlays.empty()) {
    w.WriteLength(l.overlays.size(), 1, 5, "overlays");
    for (int id : l.overlays) w.WriteConstrained(id, 0, 255, "overlay laneID");
  }
}
GenericLane ReadLane(BitReader& r) {
  const char* f = "mapem.genericLane";
  GenericLane l;
  const bool ext = r.ReadBool(f);
  bool opt[7];
  for (bool& b : opt) b = r.ReadBool(f);
  l.lane_id = static_cast<int>(r.ReadConstrained(0, 255, "mapem.laneID"));
  if (opt[0]) l.name = ReadName(r, "mapem.genericLane.name");
  if (opt[1]) l.ingress_approach = static_cast<int>(r.ReadConstrained(0, 15, f));
  if (opt[2]) l.egress_approach = static_cast<int>(r.ReadConstrained(0, 15, f));
  l.attributes = ReadLaneAttributes(r);
  if (opt[3]) l.maneuvers = static_cast<uint16_t>(ReadBitString(r, 12, "mapem.maneuvers"));
  if (r.ReadBool("mapem.nodeList")) Unsupported("mapem.nodeList: extension alternative");
  if (r.ReadBits(1, "mapem.nodeList") == 1) {
    l.computed = ReadComputed(r);
  } else {
    l.nodes.resize(r.ReadLength(2, 63, "mapem.nodeSetXY"));
    for (NodeXY& n : l.nodes) n = ReadNode(r);
  }
  if (opt[4]) {
    l.connects_to.resize(r.ReadLength(1, 16, "mapem.connectsTo"));
    for (Connection& c : l.connects_to) c = ReadConnection(r);
  }
  if (opt[5]) {
    l.overlays.resize(r.ReadLength(1, 5, "mapem.overlays"));
    for (int& id : l.overlays) id = static_cast<int>(r.ReadConstrained(0, 255, f));
  }
  if (opt[6]) SkipRegionalList(r, "mapem.genericLane.regional");
  if (ext) r.SkipSequenceExtensions(f);
  return l;
}

void WritePosition3D(BitWriter& w, const Position3D& p) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(p.elevation_dm.has_value());
  w.WriteBool(false);  // regional
  w.WriteConstrained(p.latitude, -900000000, 900000001, "refPoint.lat");
  w.WriteConstrained(p.longitude, -1800000000, 1800000001, "refPoint.long");
  if (p.elevation_dm) w.WriteConstrained(*p.elevation_dm, -4096, 61439, "refPoint.elevation");
}
Position3D ReadPosition3D(BitReader& r) {
  const char* f = "mapem.refPoint";
  Position3D p;
  const bool ext = r.ReadBool(f);
  const bool elev = r.ReadBool(f);
  const bool regional = r.ReadBool(f);
  p.latitude = static_cast<int32_t>(r.ReadConstrained(-900000000, 900000001, f));
  p.longitude = static_cast<int32_t>(r.ReadConstrained(-1800000000, 1800000001, f));
  if (elev) p.elevation_dm = static_cast<int>(r.ReadConstrained(-4096, 61439, f));
  if (regional) SkipRegionalList(r, "mapem.refPoint.regional");
  if (ext) r.SkipSequenceExtensions(f);
  return p;
}

constexpr int kSpeedLimitTypeRoots = 13;

void WriteIntersection(BitWriter& w, const IntersectionGeometry& g) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(g.name.has_value());
  w.WriteBool(g.lane_width_cm.has_value());
  w.WriteBool(!g.speed_limits.empty());
  w.WriteBool(false);  // preemptPriorityData
  w.WriteBool(false);  // regional
  if (g.name) WriteName(w, *g.name, "intersection name");
  WriteRef(w, g.id);
  w.WriteConstrained(g.revision, 0, 127, "revision");
  WritePosition3D(w, g.ref_point);
  if (g.lane_width_cm) w.WriteConstrained(*g.lane_width_cm, 0, 32767, "laneWidth");
  if (!g.speed_limits.empty()) {
    w.WriteLength(g.speed_limits.size(), 1, 9, "speedLimits");
    for (const SpeedLimit& s : g.speed_limits) {
      w.WriteEnum(s.type, kSpeedLimitTypeRoots, true, "SpeedLimitType");
      w.WriteConstrained(s.speed, 0, 8191, "Velocity");
    }
  }
  w.WriteLength(g.lanes.size(), 1, 255, "laneSet");
  for (const GenericLane& l : g.lanes) WriteLane(w, l);
}
IntersectionGeometry ReadIntersection(BitReader& r) {
  const char* f = "mapem.intersectionGeometry";
  IntersectionGeometry g;
  const bool ext = r.ReadBool(f);
  bool opt[5];
  for (bool& b : opt) b = r.ReadBool(f);
  if (opt[3]) Unsupported("mapem.preemptPriorityData");
  if (opt[0]) g.name = ReadName(r, "mapem.intersectionGeometry.name");
  g.id = ReadRef(r, "mapem.intersectionGeometry.id");
  g.revision = static_cast<int>(r.ReadConstrained(0, 127, "mapem.intersectionGeometry.revision"));
  g.ref_point = ReadPosition3D(r);
  if (opt[1]) g.lane_width_cm = static_cast<int>(r.ReadConstrained(0, 32767, "mapem.laneWidth"));
  if (opt[2]) {
    g.speed_limits.resize(r.ReadLength(1, 9, "mapem.speedLimits"));
    for (SpeedLimit& s : g.speed_limits) {
      s.type = ReadEnumRoot(r, kSpeedLimitTypeRoots, "mapem.speedLimitType");
      s.speed = static_cast<int>(r.ReadConstrained(0, 8191, "mapem.speedLimit.speed"));
    }
  }
  g.lanes.resize(r.ReadLength(1, 255, "mapem.laneSet"));
  for (GenericLane& l : g.lanes) l = ReadLane(r);
  if (opt[4]) SkipRegionalList(r, "mapem.intersectionGeometry.regional");
  if (ext) r.SkipSequenceExtensions(f);
  return g;
}

constexpr int kLayerTypeRoots = 8;

// ---- SPAT ---------------------------------------------------------------------------------------

// Read and dropped (not modelled): AdvisorySpeedList and ManeuverAssistList (both SIZE(1..16)).
void SkipAdvisorySpeeds(BitReader& r) {
  const char* f = "spatem.speeds";
  const size_t n = r.ReadLength(1, 16, f);
  for (size_t i = 0; i < n; ++i) {
    const bool ext = r.ReadBool(f);
    bool opt[5];  // speed, confidence, distance, class, regional
    for (bool& b : opt) b = r.ReadBool(f);
    r.ReadEnum(4, true, f);                      // AdvisorySpeedType
    if (opt[0]) r.ReadConstrained(0, 500, f);    // SpeedAdvice
    if (opt[1]) r.ReadConstrained(0, 7, f);      // SAESpeedConfidence
    if (opt[2]) r.ReadConstrained(0, 10000, f);  // ZoneLength
    if (opt[3]) r.ReadConstrained(0, 255, f);    // RestrictionClassID
    if (opt[4]) SkipRegionalList(r, f);
    if (ext) r.SkipSequenceExtensions(f);
  }
}
void SkipManeuverAssist(BitReader& r) {
  const char* f = "spatem.maneuverAssistList";
  const size_t n = r.ReadLength(1, 16, f);
  for (size_t i = 0; i < n; ++i) {
    const bool ext = r.ReadBool(f);
    bool opt[5];  // queueLength, availableStorageLength, waitOnStop, pedBicycleDetect, regional
    for (bool& b : opt) b = r.ReadBool(f);
    r.ReadConstrained(0, 255, f);                // connectionID
    if (opt[0]) r.ReadConstrained(0, 10000, f);  // ZoneLength
    if (opt[1]) r.ReadConstrained(0, 10000, f);
    if (opt[2]) r.ReadBool(f);
    if (opt[3]) r.ReadBool(f);
    if (opt[4]) SkipRegionalList(r, f);
    if (ext) r.SkipSequenceExtensions(f);
  }
}

void WriteTiming(BitWriter& w, const TimeChangeDetails& t) {
  // TimeChangeDetails: no extension marker, five presence bits.
  w.WriteBool(t.start_time.has_value());
  w.WriteBool(t.max_end_time.has_value());
  w.WriteBool(t.likely_time.has_value());
  w.WriteBool(t.confidence.has_value());
  w.WriteBool(t.next_time.has_value());
  if (t.start_time) w.WriteConstrained(*t.start_time, 0, 36001, "startTime");
  w.WriteConstrained(t.min_end_time, 0, 36001, "minEndTime");
  if (t.max_end_time) w.WriteConstrained(*t.max_end_time, 0, 36001, "maxEndTime");
  if (t.likely_time) w.WriteConstrained(*t.likely_time, 0, 36001, "likelyTime");
  if (t.confidence) w.WriteConstrained(*t.confidence, 0, 15, "confidence");
  if (t.next_time) w.WriteConstrained(*t.next_time, 0, 36001, "nextTime");
}
TimeChangeDetails ReadTiming(BitReader& r) {
  const char* f = "spatem.timing";
  TimeChangeDetails t;
  const bool st = r.ReadBool(f), mx = r.ReadBool(f), lk = r.ReadBool(f), cf = r.ReadBool(f);
  const bool nx = r.ReadBool(f);
  if (st) t.start_time = static_cast<int>(r.ReadConstrained(0, 36001, "spatem.startTime"));
  t.min_end_time = static_cast<int>(r.ReadConstrained(0, 36001, "spatem.minEndTime"));
  if (mx) t.max_end_time = static_cast<int>(r.ReadConstrained(0, 36001, "spatem.maxEndTime"));
  if (lk) t.likely_time = static_cast<int>(r.ReadConstrained(0, 36001, "spatem.likelyTime"));
  if (cf) t.confidence = static_cast<int>(r.ReadConstrained(0, 15, "spatem.confidence"));
  if (nx) t.next_time = static_cast<int>(r.ReadConstrained(0, 36001, "spatem.nextTime"));
  return t;
}

void WriteMovement(BitWriter& w, const MovementState& m) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(m.movement_name.has_value());
  w.WriteBool(false);  // maneuverAssistList
  w.WriteBool(false);  // regional
  if (m.movement_name) WriteName(w, *m.movement_name, "movementName");
  w.WriteConstrained(m.signal_group, 0, 255, "signalGroup");
  w.WriteLength(m.events.size(), 1, 16, "state-time-speed");
  for (const MovementEvent& e : m.events) {
    w.WriteBool(false);  // extension bit
    w.WriteBool(e.timing.has_value());
    w.WriteBool(false);  // speeds
    w.WriteBool(false);  // regional
    w.WriteConstrained(static_cast<int>(e.event_state), 0, 9, "eventState");
    if (e.timing) WriteTiming(w, *e.timing);
  }
}
MovementState ReadMovement(BitReader& r) {
  const char* f = "spatem.movementState";
  MovementState m;
  const bool ext = r.ReadBool(f);
  const bool name = r.ReadBool(f), assist = r.ReadBool(f), regional = r.ReadBool(f);
  if (name) m.movement_name = ReadName(r, "spatem.movementName");
  m.signal_group = static_cast<int>(r.ReadConstrained(0, 255, "spatem.signalGroup"));
  m.events.resize(r.ReadLength(1, 16, "spatem.state-time-speed"));
  for (MovementEvent& e : m.events) {
    const char* g = "spatem.movementEvent";
    const bool eext = r.ReadBool(g);
    const bool timing = r.ReadBool(g), speeds = r.ReadBool(g), eregional = r.ReadBool(g);
    e.event_state = static_cast<MovementPhaseState>(r.ReadConstrained(0, 9, "spatem.eventState"));
    if (timing) e.timing = ReadTiming(r);
    if (speeds) SkipAdvisorySpeeds(r);
    if (eregional) SkipRegionalList(r, "spatem.movementEvent.regional");
    if (eext) r.SkipSequenceExtensions(g);
  }
  if (assist) SkipManeuverAssist(r);
  if (regional) SkipRegionalList(r, "spatem.movementState.regional");
  if (ext) r.SkipSequenceExtensions(f);
  return m;
}

void WriteIntersectionState(BitWriter& w, const IntersectionState& s) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(s.name.has_value());
  w.WriteBool(s.moy.has_value());
  w.WriteBool(s.time_stamp.has_value());
  w.WriteBool(!s.enabled_lanes.empty());
  w.WriteBool(false);  // maneuverAssistList
  w.WriteBool(false);  // regional
  if (s.name) WriteName(w, *s.name, "intersection name");
  WriteRef(w, s.id);
  w.WriteConstrained(s.revision, 0, 127, "revision");
  WriteBitString(w, s.status, 16, "status");
  if (s.moy) w.WriteConstrained(*s.moy, 0, 527040, "moy");
  if (s.time_stamp) w.WriteConstrained(*s.time_stamp, 0, 65535, "timeStamp");
  if (!s.enabled_lanes.empty()) {
    w.WriteLength(s.enabled_lanes.size(), 1, 16, "enabledLanes");
    for (int id : s.enabled_lanes) w.WriteConstrained(id, 0, 255, "enabled laneID");
  }
  w.WriteLength(s.states.size(), 1, 255, "states");
  for (const MovementState& m : s.states) WriteMovement(w, m);
}
IntersectionState ReadIntersectionState(BitReader& r) {
  const char* f = "spatem.intersectionState";
  IntersectionState s;
  const bool ext = r.ReadBool(f);
  bool opt[6];
  for (bool& b : opt) b = r.ReadBool(f);

  if (opt[0]) s.name = ReadName(r, "spatem.intersectionState.name");
  s.id = ReadRef(r, "spatem.intersectionState.id");
  s.revision = static_cast<int>(r.ReadConstrained(0, 127, "spatem.revision"));
  s.status = static_cast<uint16_t>(ReadBitString(r, 16, "spatem.status"));
  if (opt[1]) s.moy = static_cast<int>(r.ReadConstrained(0, 527040, "spatem.moy"));
  if (opt[2]) s.time_stamp = static_cast<int>(r.ReadConstrained(0, 65535, "spatem.timeStamp"));
  if (opt[3]) {
    s.enabled_lanes.resize(r.ReadLength(1, 16, "spatem.enabledLanes"));
    for (int& id : s.enabled_lanes) id = static_cast<int>(r.ReadConstrained(0, 255, f));
  }
  s.states.resize(r.ReadLength(1, 255, "spatem.states"));
  for (MovementState& m : s.states) m = ReadMovement(r);
  if (opt[4]) SkipManeuverAssist(r);
  if (opt[5]) SkipRegionalList(r, "spatem.intersectionState.regional");
  if (ext) r.SkipSequenceExtensions(f);
  return s;
}

void CheckHeader(const ItsPduHeader& h, uint8_t message_id, const char* what) {
  if (h.message_id != message_id) {
    throw UperError(UperFailure::kConstraint, std::string(what) + ": messageID " +
                                                  std::to_string(h.message_id) + ", expected " +
                                                  std::to_string(message_id));
  }
}

}  // namespace

const char* MovementPhaseStateName(MovementPhaseState s) {
  switch (s) {
    case MovementPhaseState::kUnavailable:
      return "unavailable";
    case MovementPhaseState::kDark:
      return "dark";
    case MovementPhaseState::kStopThenProceed:
      return "stop-Then-Proceed";
    case MovementPhaseState::kStopAndRemain:
      return "stop-And-Remain";
    case MovementPhaseState::kPreMovement:
      return "pre-Movement";
    case MovementPhaseState::kPermissiveMovementAllowed:
      return "permissive-Movement-Allowed";
    case MovementPhaseState::kProtectedMovementAllowed:
      return "protected-Movement-Allowed";
    case MovementPhaseState::kPermissiveClearance:
      return "permissive-clearance";
    case MovementPhaseState::kProtectedClearance:
      return "protected-clearance";
    case MovementPhaseState::kCautionConflictingTraffic:
      return "caution-Conflicting-Traffic";
  }
  return "unavailable";
}

std::vector<uint8_t> EncodeMapem(const Mapem& m) {
  const MapData& d = m.map;
  BitWriter w;
  EncodeItsPduHeader(w, m.header);
  // MapData: extension bit, eight presence bits (roadSegments, dataParameters, restrictionList
  // and regional never sent).
  w.WriteBool(false);
  w.WriteBool(d.time_stamp.has_value());
  w.WriteBool(d.layer_type.has_value());
  w.WriteBool(d.layer_id.has_value());
  w.WriteBool(!d.intersections.empty());
  for (int i = 0; i < 4; ++i) w.WriteBool(false);
  if (d.time_stamp) w.WriteConstrained(*d.time_stamp, 0, 527040, "timeStamp");
  w.WriteConstrained(d.msg_issue_revision, 0, 127, "msgIssueRevision");
  if (d.layer_type) w.WriteEnum(*d.layer_type, kLayerTypeRoots, true, "layerType");
  if (d.layer_id) w.WriteConstrained(*d.layer_id, 0, 100, "layerID");
  if (!d.intersections.empty()) {
    w.WriteLength(d.intersections.size(), 1, 32, "intersections");
    for (const IntersectionGeometry& g : d.intersections) WriteIntersection(w, g);
  }
  return w.Finish();
}

Mapem DecodeMapem(const uint8_t* data, size_t size) {
  BitReader r(data, size);
  Mapem m;
  m.header = DecodeItsPduHeader(r);
  CheckHeader(m.header, kMessageIdMapem, "MAPEM");
  MapData& d = m.map;
  const char* f = "mapem.map";
  const bool ext = r.ReadBool(f);
  bool opt[8];
  for (bool& b : opt) b = r.ReadBool(f);
  if (opt[4]) Unsupported("mapem.roadSegments");
  if (opt[5]) Unsupported("mapem.dataParameters");
  if (opt[6]) Unsupported("mapem.restrictionList");
  if (opt[0]) d.time_stamp = static_cast<int>(r.ReadConstrained(0, 527040, "mapem.timeStamp"));
  d.msg_issue_revision = static_cast<int>(r.ReadConstrained(0, 127, "mapem.msgIssueRevision"));
  if (opt[1]) d.layer_type = ReadEnumRoot(r, kLayerTypeRoots, "mapem.layerType");
  if (opt[2]) d.layer_id = static_cast<int>(r.ReadConstrained(0, 100, "mapem.layerID"));
  if (opt[3]) {
    d.intersections.resize(r.ReadLength(1, 32, "mapem.intersections"));
    for (IntersectionGeometry& g : d.intersections) g = ReadIntersection(r);
  }
  if (opt[7]) SkipRegionalList(r, "mapem.map.regional");
  if (ext) r.SkipSequenceExtensions(f);
  r.ExpectEnd("MAPEM");
  return m;
}

std::vector<uint8_t> EncodeSpatem(const Spatem& s) {
  const Spat& p = s.spat;
  BitWriter w;
  EncodeItsPduHeader(w, s.header);
  // SPAT: extension bit, three presence bits (regional never sent).
  w.WriteBool(false);
  w.WriteBool(p.time_stamp.has_value());
  w.WriteBool(p.name.has_value());
  w.WriteBool(false);
  if (p.time_stamp) w.WriteConstrained(*p.time_stamp, 0, 527040, "timeStamp");
  if (p.name) WriteName(w, *p.name, "SPAT name");
  w.WriteLength(p.intersections.size(), 1, 32, "intersections");
  for (const IntersectionState& i : p.intersections) WriteIntersectionState(w, i);
  return w.Finish();
}

Spatem DecodeSpatem(const uint8_t* data, size_t size) {
  BitReader r(data, size);
  Spatem s;
  s.header = DecodeItsPduHeader(r);
  CheckHeader(s.header, kMessageIdSpatem, "SPATEM");
  Spat& p = s.spat;
  const char* f = "spatem.spat";
  const bool ext = r.ReadBool(f);
  const bool ts = r.ReadBool(f), name = r.ReadBool(f), regional = r.ReadBool(f);
  if (ts) p.time_stamp = static_cast<int>(r.ReadConstrained(0, 527040, "spatem.timeStamp"));
  if (name) p.name = ReadName(r, "spatem.name");
  p.intersections.resize(r.ReadLength(1, 32, "spatem.intersections"));
  for (IntersectionState& i : p.intersections) i = ReadIntersectionState(r);
  if (regional) SkipRegionalList(r, "spatem.spat.regional");
  if (ext) r.SkipSequenceExtensions(f);
  r.ExpectEnd("SPATEM");
  return s;
}

}  // namespace p2cws::v2x
