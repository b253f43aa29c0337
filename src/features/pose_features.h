// The 42 pose columns of F_t (Table II "3D pose feature"): BlazePose world landmarks mapped
// into PCNC's joint frame (docs/FEATURES.md).
//
// PCNC's 14 joints are SMPL joints in camera axes (x right, y down, z away) with the mid-hip at
// about (0, -0.141, 0.024) (medians of the released train rows); BlazePose world landmarks use
// the same axes but are centred on the hip midpoint. So
//   pose_j = scale * (world[landmark_j] - mid_hip) + offset_m
// with offset_m = the PCNC mid-hip median and scale = PCNC's median eye-to-ankle height over
// BlazePose's on real footage (see PoseMapping).
#pragma once

#include <opencv2/core/types.hpp>

#include "core/types.h"
#include "features/feature_values.h"

namespace p2cws::features {

struct PoseMapping {
  cv::Point3d offset_m{-0.0013, -0.1411, 0.0238};  // PCNC train: median mid-hip (x, y, z)
  double scale = 1.0;  // PCNC eye-to-ankle (1.11) / BlazePose eye-to-ankle (see the doc)
};

// The 42 pose columns (joint order core::kPaperJointToLandmark) of a BlazePose pose.
void PoseFeatureValues(const core::Pose3D& pose, const PoseMapping& mapping, FeatureValues* values);

}  // namespace p2cws::features
