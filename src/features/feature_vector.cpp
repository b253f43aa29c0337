#include "features/feature_vector.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace p2cws::features {

namespace {
bool Dropped(const FeatureConfig& c, int col) {
  for (const auto& d : c.drop)
    if (d == FeatureColumnName(col)) return true;
  return false;
}
}  // namespace

void ValidateFeatureConfig(const FeatureConfig& c) {
  for (const auto& d : c.drop) {
    bool known = false;
    for (int i = kNumPoseValues; i < kNumFeatureColumns; ++i) known |= d == FeatureColumnName(i);
    if (!known)
      throw core::Error(
          "feature config: cannot drop '" + d +
          "' (droppable: n_group, p_speed, v_dist, v_angle, v_speed, e_dist, e_angle, "
          "e_loc; use pose=false for the pose)");
  }
}

int FeatureDim(const FeatureConfig& c) {
  int n = c.pose ? kNumPoseValues : 0;
  for (int i = kNumPoseValues; i < kColELoc; ++i) n += Dropped(c, i) ? 0 : 1;
  if (!Dropped(c, kColELoc)) n += c.location_onehot ? kNumLocationSlots : 1;
  return n + (c.with_state ? 1 : 0);
}

void AssembleFt(const PcncRow& row, const FeatureConfig& config, float* out) {
  int k = 0;
  for (int i = config.pose ? 0 : kNumPoseValues; i < kColELoc; ++i) {
    if (i >= kNumPoseValues && !config.drop.empty() && Dropped(config, i)) continue;
    float v = row.values[i];
    if (std::isnan(v))
      v = config.missing_value;
    else if (i == kColNGroup)
      v /= config.n_group_divisor;
    out[k++] = v;
  }
  const float loc = row.values[kColELoc];
  if (!config.drop.empty() && Dropped(config, kColELoc)) {
    // e_loc left out
  } else if (config.location_onehot) {
    int slot = kNumLocationSlots - 1;  // "other" (also a missing cell)
    for (int c = 0; c < kNumLocationSlots - 1; ++c)
      if (!std::isnan(loc) && static_cast<int>(loc) == kLocationClasses[c]) slot = c;
    for (int c = 0; c < kNumLocationSlots; ++c) out[k++] = c == slot ? 1.f : 0.f;
  } else {
    out[k++] = std::isnan(loc) ? config.missing_value : loc / config.e_loc_divisor;
  }
  if (config.with_state) out[k] = static_cast<float>(row.crossing);
}

PcncRow EncodePcncRow(const PedestrianMeasurement& m, const PcncEncoding& enc) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  PcncRow r;
  r.frame = m.frame;
  for (int i = 0; i < kNumPoseValues; ++i) r.values[i] = m.pose[i];
  r.values[kColNGroup] = static_cast<float>(m.group_size);
  r.values[kColPSpeed] = m.speed_mps / enc.ped_speed_norm_mps;
  // No approaching vehicle: the reference writes 0 for distance, angle and speed.
  const bool has_vehicle = m.vehicle_distance_m.has_value();
  r.values[kColVDist] =
      has_vehicle ? std::exp(-*m.vehicle_distance_m / enc.vehicle_dist_scale_m) : 0.f;
  r.values[kColVAngle] = has_vehicle ? (m.v2p_cos ? 1.f - *m.v2p_cos : kNaN) : 0.f;
  r.values[kColVSpeed] = has_vehicle ? m.vehicle_speed_mps / enc.vehicle_speed_norm_mps : 0.f;
  const bool has_cw = m.crosswalk_distance_m.has_value();
  r.values[kColEDist] =
      has_cw ? std::exp(-*m.crosswalk_distance_m / enc.crosswalk_dist_scale_m) : 0.f;
  r.values[kColEAngle] = has_cw ? (m.crosswalk_cos ? 1.f - *m.crosswalk_cos : kNaN) : 0.f;
  r.values[kColELoc] = static_cast<float>(m.location_class);
  r.crossing = m.crossing ? 1 : 0;
  return r;
}

}  // namespace p2cws::features
