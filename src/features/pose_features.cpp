#include "features/pose_features.h"

namespace p2cws::features {

void PoseFeatureValues(const core::Pose3D& pose, const PoseMapping& m, FeatureValues* v) {
  const auto& lh = pose.world[core::kLeftHip];
  const auto& rh = pose.world[core::kRightHip];
  const double hx = 0.5 * (lh.x_m + rh.x_m), hy = 0.5 * (lh.y_m + rh.y_m),
               hz = 0.5 * (lh.z_m + rh.z_m);
  for (int j = 0; j < core::kNumPaperJoints; ++j) {
    const auto& w = pose.world[core::kPaperJointToLandmark[j]];
    (*v)[3 * j + 0] = m.scale * (w.x_m - hx) + m.offset_m.x;
    (*v)[3 * j + 1] = m.scale * (w.y_m - hy) + m.offset_m.y;
    (*v)[3 * j + 2] = m.scale * (w.z_m - hz) + m.offset_m.z;
  }
}

}  // namespace p2cws::features
