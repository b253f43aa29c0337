// F_t of Table II as values in the PCNC CSV encoding: the layout every producer (the `pcnc` and
// `metric` extractors, pose_features.h) and consumer (CSV, model input, src/intent, src/io)
// shares. Header-only and standard-library-only, so that core::PedestrianResult can carry the
// values without core linking a stage (docs/ARCHITECTURE.md).
//
// Column order (PCNC's, = F_t's): 42 pose values (14 joints x (x, y, z), joint order of
// core::kPaperJointToLandmark (core/types.h)), then n_group, p_speed, v_dist, v_angle, v_speed,
// e_dist, e_angle, e_loc. NaN marks a value the reference extractor itself leaves undefined (an
// angle with a zero motion vector) or a missing pose; the model input then gets 0, as training did.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace p2cws::features {

constexpr int kNumPoseFeatureValues = 42;
enum FeatureColumn : int {
  kFeatNGroup = 42,
  kFeatPSpeed,
  kFeatVDist,
  kFeatVAngle,
  kFeatVSpeed,
  kFeatEDist,
  kFeatEAngle,
  kFeatELoc,
  kNumFeatureValues  // 50
};
using FeatureValues = std::array<double, kNumFeatureValues>;

// "pose_3_y", "v_dist", ... for column i in [0, kNumFeatureValues); "invalid" otherwise.
inline const std::string& FeatureValueName(int i) {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (int j = 0; j < kNumPoseFeatureValues / 3; ++j)
      for (const char* axis : {"x", "y", "z"})
        n.push_back("pose_" + std::to_string(j) + "_" + axis);
    for (const char* s :
         {"n_group", "p_speed", "v_dist", "v_angle", "v_speed", "e_dist", "e_angle", "e_loc"})
      n.emplace_back(s);
    return n;
  }();
  static const std::string invalid = "invalid";
  return i >= 0 && i < kNumFeatureValues ? names[i] : invalid;
}

inline FeatureValues NanFeatureValues() {
  FeatureValues v;
  v.fill(std::numeric_limits<double>::quiet_NaN());
  return v;
}

// What the `metric` feature mode measures for one pedestrian in one frame, in SI units (the
// paper's quantities before Table II's normalisation; features::EncodePcncRow normalises).
struct PedestrianMeasurement {
  int64_t frame = 0;
  std::array<float, kNumPoseFeatureValues> pose{};  // 14 joints, PCNC's body frame
  int group_size = 0;                               // other pedestrians within the group circle
  float speed_mps = 0.f;
  std::optional<float> vehicle_distance_m;  // closest approaching vehicle; none -> 0 / 0 / 0
  std::optional<float> v2p_cos;             // cos(body direction, vehicle direction)
  float vehicle_speed_mps = 0.f;
  std::optional<float> crosswalk_distance_m;  // closest crosswalk entrance
  std::optional<float> crosswalk_cos;         // cos(body direction, entrance line)
  int location_class = -1;                    // ADE20K class index under the feet, -1 = none
  int crossing = 0;
};

}  // namespace p2cws::features
