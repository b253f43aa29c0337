// Vehicle fusion: camera vehicle tracks (ground position from the site homography) and OBU
// vehicle reports (site metres) describing the same vehicle become one object.
//
// Contract
//   Inputs : camera vehicles (VehicleObject, source "camera", position_m may be unknown),
//            accepted OBU reports (io::VehicleReport, already plausibility-checked), a gate.
//   Outputs: one VehicleObject per vehicle: "fused" pairs (the OBU's id, position, speed and
//            heading — GNSS-timed and metric — and the camera's class and track id), unpaired
//            camera vehicles, unpaired OBU vehicles ("obu"). Pairs are chosen greedily by
//            increasing distance, each side used at most once, only within `gate_m`.
//   Errors : none.
// Example
//   auto vehicles = FuseVehicles(camera, validator.Vehicles(now_s), /*gate_m=*/3.0);
#pragma once

#include <vector>

#include "io/vehicle_report.h"
#include "service/messages.h"

namespace p2cws::service {

std::vector<VehicleObject> FuseVehicles(const std::vector<VehicleObject>& camera,
                                        const std::vector<io::VehicleReport>& obu, double gate_m);

}  // namespace p2cws::service
