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
  if (c.mode != "pcnc" && c.mode != "metric")
    throw core::Error("feature config: mode '" + c.mode + "' is not pcnc or metric");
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

features::FeatureValues EncodeFeatureValues(const PedestrianMeasurement& m,
                                            const PcncEncoding& enc) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  features::FeatureValues v;
  for (int i = 0; i < kNumPoseValues; ++i) v[i] = m.pose[i];
  v[kColNGroup] = static_cast<double>(m.group_size);
  v[kColPSpeed] = static_cast<double>(m.speed_mps) / enc.ped_speed_norm_mps;
  // No approaching vehicle: the reference writes 0 for distance, angle and speed.
  const bool has_vehicle = m.vehicle_distance_m.has_value();
  v[kColVDist] =
      has_vehicle ? std::exp(-static_cast<double>(*m.vehicle_distance_m) / enc.vehicle_dist_scale_m)
                  : 0.0;
  v[kColVAngle] = has_vehicle ? (m.v2p_cos ? 1.0 - static_cast<double>(*m.v2p_cos) : kNaN) : 0.0;
  v[kColVSpeed] =
      has_vehicle ? static_cast<double>(m.vehicle_speed_mps) / enc.vehicle_speed_norm_mps : 0.0;
  const bool has_cw = m.crosswalk_distance_m.has_value();
  v[kColEDist] =
      has_cw ? std::exp(-static_cast<double>(*m.crosswalk_distance_m) / enc.crosswalk_dist_scale_m)
             : 0.0;
  v[kColEAngle] =
      has_cw ? (m.crosswalk_cos ? 1.0 - static_cast<double>(*m.crosswalk_cos) : kNaN) : 0.0;
  v[kColELoc] = static_cast<double>(m.location_class);
  return v;
}

PcncRow ToPcncRow(int64_t frame, const features::FeatureValues& v, int crossing) {
  PcncRow r;
  r.frame = frame;
  for (int i = 0; i < kNumFeatureColumns; ++i) r.values[i] = static_cast<float>(v[i]);
  r.crossing = crossing ? 1 : 0;
  return r;
}

PcncRow EncodePcncRow(const PedestrianMeasurement& m, const PcncEncoding& enc) {
  return ToPcncRow(m.frame, EncodeFeatureValues(m, enc), m.crossing);
}

}  // namespace p2cws::features
