// Camera vehicle tracks and OBU / CAM vehicle reports paired one to one on the ground plane:
// all pairs within the gate, nearest first (ties: camera order, then report order). A pair is
// one vehicle: the report's GNSS position, speed and heading, tagged with the camera track. The
// warning stage (pipeline.h) and the MQTT object list (service/fusion.h) use this one rule.
#pragma once

#include <opencv2/core/types.hpp>
#include <vector>

namespace p2cws::pipeline {

struct VehiclePair {
  int camera = -1;  // index into the camera positions, -1: a report alone
  int report = -1;  // index into the report positions, -1: a camera vehicle alone
};

// Every camera vehicle in order (with its report or -1), then every unpaired report in order.
// A camera position that is not finite pairs with nothing.
std::vector<VehiclePair> PairVehicles(const std::vector<cv::Point2d>& camera_m,
                                      const std::vector<cv::Point2d>& report_m, double gate_m);

}  // namespace p2cws::pipeline
