// Sample messages shared by the V2X tests and the fuzz seed-corpus generator.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geo.h"
#include "v2x/cam.h"
#include "v2x/geonet.h"
#include "v2x/its_time.h"

namespace p2cws::v2x::testing {

// The site every V2X test uses: Munich Marienplatz, the RSU at the site origin.
inline core::GeoPosition TestSiteOrigin() { return {48.137154, 11.576124, 520.0}; }
constexpr int64_t kTestEpochUs = 1700000000000000;  // 2023-11-14T22:13:20Z

// A plain passenger-car CAM with the given position (0.1 micro-degree) and speed.
inline Cam PassengerCarCam(uint32_t station_id, int64_t gen_utc_us, int32_t lat, int32_t lon,
                           int speed_cm_s, int heading_0_1deg) {
  Cam cam;
  cam.header.station_id = station_id;
  cam.generation_delta_time = GenerationDeltaTime(TimestampItsFromUtcUs(gen_utc_us));
  cam.station_type = kStationPassengerCar;
  cam.reference_position.latitude = lat;
  cam.reference_position.longitude = lon;
  cam.reference_position.semi_major_confidence = 250;
  cam.reference_position.semi_minor_confidence = 150;
  cam.reference_position.semi_major_orientation = 900;
  cam.reference_position.altitude = 52000;
  cam.reference_position.altitude_confidence = 6;
  BasicVehicleContainerHighFrequency hf;
  hf.heading = {heading_0_1deg, 10};
  hf.speed = {speed_cm_s, 20};
  hf.drive_direction = 0;
  hf.vehicle_length = {45, 0};
  hf.vehicle_width = 18;
  hf.longitudinal_acceleration = {0, 5};
  hf.curvature = {0, 7};
  hf.curvature_calculation_mode = 2;
  hf.yaw_rate = {0, 8};
  cam.vehicle_hf = hf;
  return cam;
}

// A CAM with every optional container and component present.
inline Cam KitchenSinkCam(int64_t gen_utc_us) {
  Cam cam = PassengerCarCam(555, gen_utc_us, 481372000, 115762000, 1389, 900);
  BasicVehicleContainerHighFrequency& hf = *cam.vehicle_hf;
  hf.longitudinal_acceleration = {-15, 5};
  hf.curvature = {-250, 3};
  hf.curvature_calculation_mode = 1;
  hf.yaw_rate = {-100, 3};
  hf.acceleration_control = 0x41;
  hf.lane_position = 2;
  hf.steering_wheel_angle = SteeringWheelAngle{-10, 2};
  hf.lateral_acceleration = Acceleration{3, 4};
  hf.vertical_acceleration = Acceleration{-2, 6};
  hf.performance_class = 1;
  hf.cen_dsrc_tolling_zone = CenDsrcTollingZone{481000000, 115000000, 77};
  BasicVehicleContainerLowFrequency lf;
  lf.vehicle_role = 6;
  lf.exterior_lights = 0x81;
  lf.path_history = {PathPoint{100, -200, 10, 5}, PathPoint{131072, 131072, 12800, 0}};
  cam.low_frequency = lf;
  SpecialVehicleContainer sv;
  sv.kind = SpecialVehicleContainer::kEmergency;
  sv.light_bar_siren_in_use = 3;
  sv.incident_indication = CauseCode{97, 4};
  sv.emergency_priority = 2;
  cam.special_vehicle = sv;
  return cam;
}

// The datagram a vehicle would send: GN SHB + BTP-B port 2001 around the CAM.
inline std::vector<uint8_t> CamDatagram(const Cam& cam, int64_t gen_utc_us) {
  GnConfig gn;
  gn.station_type = kStationPassengerCar;
  gn.mid = {0x0a, 1, 2, 3, 4, static_cast<uint8_t>(cam.header.station_id & 0xFF)};
  gn.mobile = true;
  GnPositionVector pv;
  pv.latitude = cam.reference_position.latitude;
  pv.longitude = cam.reference_position.longitude;
  if (cam.vehicle_hf) {
    pv.speed_cm_s = cam.vehicle_hf->speed.value;
    pv.heading_0_1deg = cam.vehicle_hf->heading.value % 3600;
  }
  return BuildShbBtpB(gn, pv, TimestampItsFromUtcUs(gen_utc_us), kBtpPortCam, EncodeCam(cam),
                      kTrafficClassCpm, 1000);
}

}  // namespace p2cws::v2x::testing
