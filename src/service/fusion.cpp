#include "service/fusion.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace p2cws::service {

std::vector<VehicleObject> FuseVehicles(const std::vector<VehicleObject>& camera,
                                        const std::vector<io::VehicleReport>& obu, double gate_m) {
  // All pairs within the gate, nearest first (ties: camera order, then OBU order).
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t i = 0; i < camera.size(); ++i) {
    const cv::Point2d& c = camera[i].position_m;
    if (!std::isfinite(c.x) || !std::isfinite(c.y)) continue;
    for (size_t j = 0; j < obu.size(); ++j) {
      const double d = std::hypot(c.x - obu[j].position_m.x, c.y - obu[j].position_m.y);
      if (d <= gate_m) pairs.emplace_back(d, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> cam_to_obu(camera.size(), -1), obu_used(obu.size(), 0);
  for (const auto& [d, i, j] : pairs) {
    if (cam_to_obu[i] >= 0 || obu_used[j]) continue;
    cam_to_obu[i] = static_cast<int>(j);
    obu_used[j] = 1;
  }
  std::vector<VehicleObject> out;
  for (size_t i = 0; i < camera.size(); ++i) {
    VehicleObject v = camera[i];
    if (cam_to_obu[i] >= 0) {
      const io::VehicleReport& r = obu[cam_to_obu[i]];
      v.id = "obu-" + r.id;
      v.source = "fused";
      v.position_m = r.position_m;
      v.speed_mps = r.speed_mps;
      v.heading_deg = r.heading_deg;
    }
    out.push_back(std::move(v));
  }
  for (size_t j = 0; j < obu.size(); ++j) {
    if (obu_used[j]) continue;
    VehicleObject v;
    v.id = "obu-" + obu[j].id;
    v.source = "obu";
    v.cls = obu[j].length_m > 7 ? core::ObjectClass::kTruck : core::ObjectClass::kCar;
    v.position_m = obu[j].position_m;
    v.speed_mps = obu[j].speed_mps;
    v.heading_deg = obu[j].heading_deg;
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace p2cws::service
