#include "v2x/cam.h"

namespace p2cws::v2x {

core::Indicator IndicatorFromExteriorLights(uint8_t exterior_lights) {
  const bool left = (exterior_lights & kLeftTurnSignalOn) != 0;
  const bool right = (exterior_lights & kRightTurnSignalOn) != 0;
  if (left == right) return core::Indicator::kNone;  // neither, or hazard lights
  return left ? core::Indicator::kLeft : core::Indicator::kRight;
}

namespace {

// ENUMERATED with an extension marker whose value may be an extension (stored as -1 - index).
void WriteEnumExt(BitWriter& w, int value, int root_count, const char* field) {
  if (value >= 0) {
    w.WriteEnum(value, root_count, true, field);
  } else {
    w.WriteBool(true);
    w.WriteNormallySmall(static_cast<uint64_t>(-1 - value));
  }
}

void EncodeCenDsrc(BitWriter& w, const CenDsrcTollingZone& z) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(z.zone_id.has_value());
  w.WriteConstrained(z.latitude, -900000000, 900000001, "protectedZoneLatitude");
  w.WriteConstrained(z.longitude, -1800000000, 1800000001, "protectedZoneLongitude");
  if (z.zone_id) w.WriteConstrained(*z.zone_id, 0, 134217727, "cenDsrcTollingZoneID");
}

CenDsrcTollingZone DecodeCenDsrc(BitReader& r) {
  const char* f = "cam.highFrequencyContainer.cenDsrcTollingZone";
  const bool ext = r.ReadBool(f);
  const bool has_id = r.ReadBool(f);
  CenDsrcTollingZone z;
  z.latitude = static_cast<int32_t>(r.ReadConstrained(-900000000, 900000001, f));
  z.longitude = static_cast<int32_t>(r.ReadConstrained(-1800000000, 1800000001, f));
  if (has_id) z.zone_id = static_cast<uint32_t>(r.ReadConstrained(0, 134217727, f));
  if (ext) r.SkipSequenceExtensions(f);
  return z;
}

void EncodeVehicleHf(BitWriter& w, const BasicVehicleContainerHighFrequency& c) {
  // No extension marker; seven OPTIONAL components -> seven presence bits (X.691 19.2).
  w.WriteBool(c.acceleration_control.has_value());
  w.WriteBool(c.lane_position.has_value());
  w.WriteBool(c.steering_wheel_angle.has_value());
  w.WriteBool(c.lateral_acceleration.has_value());
  w.WriteBool(c.vertical_acceleration.has_value());
  w.WriteBool(c.performance_class.has_value());
  w.WriteBool(c.cen_dsrc_tolling_zone.has_value());
  EncodeHeading(w, c.heading);
  EncodeSpeed(w, c.speed);
  w.WriteEnum(c.drive_direction, 3, false, "driveDirection");
  w.WriteConstrained(c.vehicle_length.value, 1, 1023, "vehicleLengthValue");
  w.WriteEnum(c.vehicle_length.confidence_indication, 5, false, "vehicleLengthConfidence");
  w.WriteConstrained(c.vehicle_width, 1, 62, "vehicleWidth");
  EncodeAcceleration(w, c.longitudinal_acceleration);
  w.WriteConstrained(c.curvature.value, -1023, 1023, "curvatureValue");
  w.WriteEnum(c.curvature.confidence, 8, false, "curvatureConfidence");
  WriteEnumExt(w, c.curvature_calculation_mode, 3, "curvatureCalculationMode");
  w.WriteConstrained(c.yaw_rate.value, -32766, 32767, "yawRateValue");
  w.WriteEnum(c.yaw_rate.confidence, 9, false, "yawRateConfidence");
  if (c.acceleration_control) w.WriteBits(*c.acceleration_control, 7);
  if (c.lane_position) w.WriteConstrained(*c.lane_position, -1, 14, "lanePosition");
  if (c.steering_wheel_angle) {
    w.WriteConstrained(c.steering_wheel_angle->value, -511, 512, "steeringWheelAngleValue");
    w.WriteConstrained(c.steering_wheel_angle->confidence, 1, 127, "steeringWheelAngleConf");
  }
  if (c.lateral_acceleration) EncodeAcceleration(w, *c.lateral_acceleration);
  if (c.vertical_acceleration) EncodeAcceleration(w, *c.vertical_acceleration);
  if (c.performance_class) w.WriteConstrained(*c.performance_class, 0, 7, "performanceClass");
  if (c.cen_dsrc_tolling_zone) EncodeCenDsrc(w, *c.cen_dsrc_tolling_zone);
}

BasicVehicleContainerHighFrequency DecodeVehicleHf(BitReader& r) {
  const char* f = "cam.basicVehicleContainerHighFrequency";
  bool opt[7];
  for (bool& b : opt) b = r.ReadBool(f);
  BasicVehicleContainerHighFrequency c;
  c.heading = DecodeHeading(r, "cam.highFrequency.heading");
  c.speed = DecodeSpeed(r, "cam.highFrequency.speed");
  c.drive_direction = r.ReadEnum(3, false, "cam.highFrequency.driveDirection");
  c.vehicle_length.value = static_cast<int>(r.ReadConstrained(1, 1023, "cam.vehicleLength"));
  c.vehicle_length.confidence_indication = r.ReadEnum(5, false, "cam.vehicleLength");
  c.vehicle_width = static_cast<int>(r.ReadConstrained(1, 62, "cam.vehicleWidth"));
  c.longitudinal_acceleration = DecodeAcceleration(r, "cam.longitudinalAcceleration");
  c.curvature.value = static_cast<int>(r.ReadConstrained(-1023, 1023, "cam.curvature"));
  c.curvature.confidence = r.ReadEnum(8, false, "cam.curvature");
  c.curvature_calculation_mode = r.ReadEnum(3, true, "cam.curvatureCalculationMode");
  c.yaw_rate.value = static_cast<int>(r.ReadConstrained(-32766, 32767, "cam.yawRate"));
  c.yaw_rate.confidence = r.ReadEnum(9, false, "cam.yawRate");
  if (opt[0]) c.acceleration_control = static_cast<uint8_t>(r.ReadBits(7, f));
  if (opt[1]) c.lane_position = static_cast<int>(r.ReadConstrained(-1, 14, "cam.lanePosition"));
  if (opt[2]) {
    SteeringWheelAngle s;
    s.value = static_cast<int>(r.ReadConstrained(-511, 512, "cam.steeringWheelAngle"));
    s.confidence = static_cast<int>(r.ReadConstrained(1, 127, "cam.steeringWheelAngle"));
    c.steering_wheel_angle = s;
  }
  if (opt[3]) c.lateral_acceleration = DecodeAcceleration(r, "cam.lateralAcceleration");
  if (opt[4]) c.vertical_acceleration = DecodeAcceleration(r, "cam.verticalAcceleration");
  if (opt[5]) c.performance_class = static_cast<int>(r.ReadConstrained(0, 7, f));
  if (opt[6]) c.cen_dsrc_tolling_zone = DecodeCenDsrc(r);
  return c;
}

void EncodeRsuHf(BitWriter& w, const RsuContainerHighFrequency& c) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(!c.protected_zones.empty());
  if (c.protected_zones.empty()) return;
  w.WriteLength(c.protected_zones.size(), 1, kProtectedZonesMax, "protectedCommunicationZones");
  for (const ProtectedCommunicationZone& z : c.protected_zones) {
    w.WriteBool(false);  // extension bit
    w.WriteBool(z.expiry_time.has_value());
    w.WriteBool(z.radius_m.has_value());
    w.WriteBool(z.zone_id.has_value());
    // ProtectedZoneType: one root value, temporaryCenDsrcTolling is the first extension.
    if (z.zone_type == 0) {
      w.WriteBool(false);
    } else {
      w.WriteBool(true);
      w.WriteNormallySmall(static_cast<uint64_t>(z.zone_type - 1));
    }
    if (z.expiry_time) EncodeTimestampIts(w, *z.expiry_time, "expiryTime");
    w.WriteConstrained(z.latitude, -900000000, 900000001, "protectedZoneLatitude");
    w.WriteConstrained(z.longitude, -1800000000, 1800000001, "protectedZoneLongitude");
    if (z.radius_m) w.WriteConstrainedExt(*z.radius_m, 1, 255, "protectedZoneRadius");
    if (z.zone_id) w.WriteConstrained(*z.zone_id, 0, 134217727, "protectedZoneID");
  }
}

RsuContainerHighFrequency DecodeRsuHf(BitReader& r) {
  const char* f = "cam.rsuContainerHighFrequency";
  const bool ext = r.ReadBool(f);
  const bool has_zones = r.ReadBool(f);
  RsuContainerHighFrequency c;
  if (has_zones) {
    c.protected_zones.resize(r.ReadLength(1, kProtectedZonesMax, f));
    for (ProtectedCommunicationZone& z : c.protected_zones) {
      const bool zext = r.ReadBool(f);
      const bool has_expiry = r.ReadBool(f), has_radius = r.ReadBool(f), has_id = r.ReadBool(f);
      const int type = r.ReadEnum(1, true, "cam.protectedZoneType");
      z.zone_type = type >= 0 ? type : 1 + (-1 - type);
      if (has_expiry) z.expiry_time = DecodeTimestampIts(r, "cam.protectedZone.expiryTime");
      z.latitude = static_cast<int32_t>(r.ReadConstrained(-900000000, 900000001, f));
      z.longitude = static_cast<int32_t>(r.ReadConstrained(-1800000000, 1800000001, f));
      if (has_radius) {
        bool in_root = true;
        const int64_t rad = r.ReadConstrainedExt(1, 255, "cam.protectedZoneRadius", &in_root);
        if (!in_root && (rad < 1 || rad > 1000000)) {
          throw UperError(UperFailure::kConstraint, "cam.protectedZoneRadius: implausible");
        }
        z.radius_m = static_cast<int>(rad);
      }
      if (has_id) z.zone_id = static_cast<uint32_t>(r.ReadConstrained(0, 134217727, f));
      if (zext) r.SkipSequenceExtensions(f);
    }
  }
  if (ext) r.SkipSequenceExtensions(f);
  return c;
}

void EncodeLowFrequency(BitWriter& w, const BasicVehicleContainerLowFrequency& c) {
  w.WriteBool(false);  // CHOICE extension bit; one root alternative -> no index bits
  w.WriteEnum(c.vehicle_role, 16, false, "vehicleRole");
  w.WriteBits(c.exterior_lights, 8);
  EncodePathHistory(w, c.path_history);
}

void EncodeClosedLanes(BitWriter& w, const ClosedLanes& c) {
  w.WriteBool(false);  // extension bit
  w.WriteBool(c.inner_hard_shoulder_status.has_value());
  w.WriteBool(c.outer_hard_shoulder_status.has_value());
  w.WriteBool(c.driving_lane_status.has_value());
  if (c.inner_hard_shoulder_status) {
    w.WriteEnum(*c.inner_hard_shoulder_status, 3, false, "innerhardShoulderStatus");
  }
  if (c.outer_hard_shoulder_status) {
    w.WriteEnum(*c.outer_hard_shoulder_status, 3, false, "outerhardShoulderStatus");
  }
  if (c.driving_lane_status) {
    w.WriteLength(c.driving_lane_status->size(), 1, 13, "drivingLaneStatus");
    for (bool b : *c.driving_lane_status) w.WriteBool(b);
  }
}

ClosedLanes DecodeClosedLanes(BitReader& r) {
  const char* f = "cam.roadWorks.closedLanes";
  const bool ext = r.ReadBool(f);
  const bool a = r.ReadBool(f), b = r.ReadBool(f), c = r.ReadBool(f);
  ClosedLanes l;
  if (a) l.inner_hard_shoulder_status = r.ReadEnum(3, false, f);
  if (b) l.outer_hard_shoulder_status = r.ReadEnum(3, false, f);
  if (c) {
    std::vector<bool> bits(r.ReadLength(1, 13, f));
    for (auto&& bit : bits) bit = r.ReadBool(f);
    l.driving_lane_status = bits;
  }
  if (ext) r.SkipSequenceExtensions(f);
  return l;
}

void EncodeSpecialVehicle(BitWriter& w, const SpecialVehicleContainer& s) {
  w.WriteBool(false);  // CHOICE extension bit
  w.WriteConstrained(s.kind, 0, 6, "specialVehicleContainer");
  switch (s.kind) {
    case SpecialVehicleContainer::kPublicTransport:
      w.WriteBool(s.pt_activation_type.has_value());
      w.WriteBool(s.embarkation_status);
      if (s.pt_activation_type) {
        w.WriteConstrained(*s.pt_activation_type, 0, 255, "ptActivationType");
        w.WriteLength(s.pt_activation_data.size(), 1, 20, "ptActivationData");
        w.WriteOctets(s.pt_activation_data.data(), s.pt_activation_data.size());
      }
      break;
    case SpecialVehicleContainer::kSpecialTransport:
      w.WriteBits(s.special_transport_type, 4);
      w.WriteBits(s.light_bar_siren_in_use, 2);
      break;
    case SpecialVehicleContainer::kDangerousGoods:
      w.WriteEnum(s.dangerous_goods_basic, 20, false, "dangerousGoodsBasic");
      break;
    case SpecialVehicleContainer::kRoadWorks:
      w.WriteBool(s.roadworks_sub_cause_code.has_value());
      w.WriteBool(s.closed_lanes.has_value());
      if (s.roadworks_sub_cause_code) {
        w.WriteConstrained(*s.roadworks_sub_cause_code, 0, 255, "roadworksSubCauseCode");
      }
      w.WriteBits(s.light_bar_siren_in_use, 2);
      if (s.closed_lanes) EncodeClosedLanes(w, *s.closed_lanes);
      break;
    case SpecialVehicleContainer::kRescue:
      w.WriteBits(s.light_bar_siren_in_use, 2);
      break;
    case SpecialVehicleContainer::kEmergency:
      w.WriteBool(s.incident_indication.has_value());
      w.WriteBool(s.emergency_priority.has_value());
      w.WriteBits(s.light_bar_siren_in_use, 2);
      if (s.incident_indication) EncodeCauseCode(w, *s.incident_indication);
      if (s.emergency_priority) w.WriteBits(*s.emergency_priority, 2);
      break;
    case SpecialVehicleContainer::kSafetyCar:
      w.WriteBool(s.incident_indication.has_value());
      w.WriteBool(s.traffic_rule.has_value());
      w.WriteBool(s.speed_limit_kmh.has_value());
      w.WriteBits(s.light_bar_siren_in_use, 2);
      if (s.incident_indication) EncodeCauseCode(w, *s.incident_indication);
      if (s.traffic_rule) WriteEnumExt(w, *s.traffic_rule, 4, "trafficRule");
      if (s.speed_limit_kmh) w.WriteConstrained(*s.speed_limit_kmh, 1, 255, "speedLimit");
      break;
  }
}

SpecialVehicleContainer DecodeSpecialVehicleAlternative(BitReader& r, int kind) {
  const char* f = "cam.specialVehicleContainer";
  SpecialVehicleContainer s;
  s.kind = static_cast<SpecialVehicleContainer::Kind>(kind);
  switch (s.kind) {
    case SpecialVehicleContainer::kPublicTransport: {
      const bool has_pt = r.ReadBool(f);
      s.embarkation_status = r.ReadBool(f);
      if (has_pt) {
        s.pt_activation_type = static_cast<int>(r.ReadConstrained(0, 255, f));
        s.pt_activation_data = r.ReadOctets(r.ReadLength(1, 20, f), f);
      }
      break;
    }
    case SpecialVehicleContainer::kSpecialTransport:
      s.special_transport_type = static_cast<uint8_t>(r.ReadBits(4, f));
      s.light_bar_siren_in_use = static_cast<uint8_t>(r.ReadBits(2, f));
      break;
    case SpecialVehicleContainer::kDangerousGoods:
      s.dangerous_goods_basic = r.ReadEnum(20, false, f);
      break;
    case SpecialVehicleContainer::kRoadWorks: {
      const bool has_sub = r.ReadBool(f), has_lanes = r.ReadBool(f);
      if (has_sub) s.roadworks_sub_cause_code = static_cast<int>(r.ReadConstrained(0, 255, f));
      s.light_bar_siren_in_use = static_cast<uint8_t>(r.ReadBits(2, f));
      if (has_lanes) s.closed_lanes = DecodeClosedLanes(r);
      break;
    }
    case SpecialVehicleContainer::kRescue:
      s.light_bar_siren_in_use = static_cast<uint8_t>(r.ReadBits(2, f));
      break;
    case SpecialVehicleContainer::kEmergency: {
      const bool has_inc = r.ReadBool(f), has_prio = r.ReadBool(f);
      s.light_bar_siren_in_use = static_cast<uint8_t>(r.ReadBits(2, f));
      if (has_inc) s.incident_indication = DecodeCauseCode(r, f);
      if (has_prio) s.emergency_priority = static_cast<uint8_t>(r.ReadBits(2, f));
      break;
    }
    case SpecialVehicleContainer::kSafetyCar: {
      const bool has_inc = r.ReadBool(f), has_rule = r.ReadBool(f), has_limit = r.ReadBool(f);
      s.light_bar_siren_in_use = static_cast<uint8_t>(r.ReadBits(2, f));
      if (has_inc) s.incident_indication = DecodeCauseCode(r, f);
      if (has_rule) s.traffic_rule = r.ReadEnum(4, true, f);
      if (has_limit) s.speed_limit_kmh = static_cast<int>(r.ReadConstrained(1, 255, f));
      break;
    }
  }
  return s;
}

}  // namespace

std::vector<uint8_t> EncodeCam(const Cam& cam) {
  if (cam.vehicle_hf.has_value() == cam.rsu_hf.has_value()) {
    throw core::Error("EncodeCam: exactly one high-frequency container (vehicle or RSU) is needed");
  }
  BitWriter w;
  EncodeItsPduHeader(w, cam.header);
  // CoopAwareness: generationDeltaTime, camParameters.
  w.WriteConstrained(cam.generation_delta_time, 0, 65535, "generationDeltaTime");
  // CamParameters: extension bit, two presence bits (lowFrequency, specialVehicle).
  w.WriteBool(false);
  w.WriteBool(cam.low_frequency.has_value());
  w.WriteBool(cam.special_vehicle.has_value());
  // BasicContainer: extension bit, stationType, referencePosition.
  w.WriteBool(false);
  w.WriteConstrained(cam.station_type, 0, 255, "stationType");
  EncodeReferencePosition(w, cam.reference_position);
  // HighFrequencyContainer: CHOICE extension bit, 1-bit index of two root alternatives.
  w.WriteBool(false);
  w.WriteBool(cam.rsu_hf.has_value());
  if (cam.vehicle_hf) EncodeVehicleHf(w, *cam.vehicle_hf);
  if (cam.rsu_hf) EncodeRsuHf(w, *cam.rsu_hf);
  if (cam.low_frequency) EncodeLowFrequency(w, *cam.low_frequency);
  if (cam.special_vehicle) EncodeSpecialVehicle(w, *cam.special_vehicle);
  return w.Finish();
}

Cam DecodeCam(const uint8_t* data, size_t size) {
  BitReader r(data, size);
  Cam cam;
  cam.header = DecodeItsPduHeader(r);
  cam.generation_delta_time =
      static_cast<uint16_t>(r.ReadConstrained(0, 65535, "cam.generationDeltaTime"));
  const bool params_ext = r.ReadBool("cam.camParameters");
  const bool has_lf = r.ReadBool("cam.camParameters");
  const bool has_special = r.ReadBool("cam.camParameters");
  const bool basic_ext = r.ReadBool("cam.basicContainer");
  cam.station_type = static_cast<int>(r.ReadConstrained(0, 255, "cam.basicContainer.stationType"));
  cam.reference_position = DecodeReferencePosition(r, "cam.basicContainer.referencePosition");
  if (basic_ext) r.SkipSequenceExtensions("cam.basicContainer");
  if (r.ReadBool("cam.highFrequencyContainer")) {
    throw UperError(UperFailure::kUnsupported,
                    "cam.highFrequencyContainer: an alternative added after CAM V1.4.1");
  }
  if (r.ReadBool("cam.highFrequencyContainer")) {
    cam.rsu_hf = DecodeRsuHf(r);
  } else {
    cam.vehicle_hf = DecodeVehicleHf(r);
  }
  if (has_lf) {
    if (r.ReadBool("cam.lowFrequencyContainer")) {
      r.ReadNormallySmall("cam.lowFrequencyContainer");  // a later alternative: skip it whole
      r.SkipOpenType("cam.lowFrequencyContainer");
    } else {
      BasicVehicleContainerLowFrequency lf;
      lf.vehicle_role = r.ReadEnum(16, false, "cam.lowFrequency.vehicleRole");
      lf.exterior_lights = static_cast<uint8_t>(r.ReadBits(8, "cam.lowFrequency.exteriorLights"));
      lf.path_history = DecodePathHistory(r, "cam.lowFrequency.pathHistory");
      cam.low_frequency = lf;
    }
  }
  if (has_special) {
    if (r.ReadBool("cam.specialVehicleContainer")) {
      r.ReadNormallySmall("cam.specialVehicleContainer");
      r.SkipOpenType("cam.specialVehicleContainer");
    } else {
      const int kind = static_cast<int>(r.ReadConstrained(0, 6, "cam.specialVehicleContainer"));
      cam.special_vehicle = DecodeSpecialVehicleAlternative(r, kind);
    }
  }
  if (params_ext) r.SkipSequenceExtensions("cam.camParameters");
  r.ExpectEnd("CAM");
  return cam;
}

}  // namespace p2cws::v2x
