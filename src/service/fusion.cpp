#include "service/fusion.h"

#include "pipeline/fusion.h"

namespace p2cws::service {

std::vector<VehicleObject> FuseVehicles(const std::vector<VehicleObject>& camera,
                                        const std::vector<io::VehicleReport>& obu, double gate_m) {
  std::vector<cv::Point2d> camera_m, obu_m;
  for (const auto& v : camera) camera_m.push_back(v.position_m);
  for (const auto& r : obu) obu_m.push_back(r.position_m);
  std::vector<VehicleObject> out;
  for (const pipeline::VehiclePair& p : pipeline::PairVehicles(camera_m, obu_m, gate_m)) {
    VehicleObject v;
    if (p.camera >= 0) {
      v = camera[p.camera];
      if (p.report >= 0) v.source = "fused";
    } else {
      v.source = "obu";
      v.cls = obu[p.report].length_m > 7 ? core::ObjectClass::kTruck : core::ObjectClass::kCar;
    }
    if (p.report >= 0) {
      const io::VehicleReport& r = obu[p.report];
      v.id = "obu-" + r.id;
      v.position_m = r.position_m;
      v.speed_mps = r.speed_mps;
      v.heading_compass_deg = r.heading_compass_deg;
    }
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<VehicleObject> VehicleObjects(const core::FrameResult& r) {
  std::vector<VehicleObject> out;
  for (const core::GroundVehicle& g : r.vehicles) {
    VehicleObject v;
    v.position_m = g.position_m;
    v.camera_track_id = g.from_obu ? g.fused_track_id : static_cast<int>(g.id);
    if (g.from_obu) {
      v.id = "obu-" + g.label;
      v.source = g.fused_track_id >= 0 ? "fused" : "obu";
      v.speed_mps = g.speed_mps;
      v.heading_compass_deg = g.heading_compass_deg;
      v.cls = g.length_m > 7 ? core::ObjectClass::kTruck : core::ObjectClass::kCar;
    } else {
      v.id = "cam-" + std::to_string(g.id);
      v.source = "camera";
    }
    for (const auto& t : r.tracks)
      if (t.id == v.camera_track_id) v.cls = t.cls;
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace p2cws::service
