// F_t of Table II as values in the PCNC CSV encoding, shared by the producers (src/analysis,
// which measures them) and the consumers (src/features: CSV, model input; src/intent).
//
// Column order (PCNC's, = F_t's): 42 pose values (14 joints x (x, y, z), joint order of
// core::kPaperJointToLandmark), then n_group, p_speed, v_dist, v_angle, v_speed, e_dist,
// e_angle, e_loc. NaN marks a value the reference extractor itself leaves undefined (an angle
// with a zero motion vector) or a missing pose; the model input then gets 0, as training did.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace p2cws::core {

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
const std::string& FeatureValueName(int i);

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

}  // namespace p2cws::core
