#include "core/feature_values.h"

#include <vector>

namespace p2cws::core {

const std::string& FeatureValueName(int i) {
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

}  // namespace p2cws::core
