// F_t of Table II: the per-time-step input vector of the intention models, and the encoding
// that turns measured quantities (metres, m/s, cosines) into the PCNC CSV values.
//
//   F_t = [f_pose (42); N_group; s_ped; d_veh; angle(v2p); s_veh; d_cw; angle(cw); l_sem]  (50)
//         (+ the current crossing state when FeatureConfig::with_state: 51)
//
// The released PCNC CSVs already hold normalised values for every column except the two
// below (see pcnc_csv.h); FeatureConfig's defaults reproduce what the reference training code
// feeds its models: e_loc / 50, n_group as is, missing cells -> 0.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "features/feature_values.h"
#include "features/pcnc_csv.h"

namespace p2cws::features {

struct FeatureConfig {
  // Which extractor computed the rows (docs/FEATURES.md): "pcnc" (the reference's pixel
  // arithmetic; the released PCNC CSVs) or "metric" (the paper's equations in metres). A model
  // records it; the run-time pipeline refuses to feed it rows of the other mode.
  std::string mode = "pcnc";
  bool with_state = true;       // append `crossing` of the same row (Table III "with state")
  float missing_value = 0.f;    // a missing cell (NaN) becomes this (reference: nan_to_num)
  float e_loc_divisor = 50.f;   // ADE20K class index / 50, as the reference code scales it
  float n_group_divisor = 1.f;  // Table II says 10; the reference feeds the raw count
  // Beyond the paper (defaults = the paper's F_t):
  bool pose = true;               // false: drop the 42 pose values
  bool location_onehot = false;   // e_loc as one-hot over kLocationClasses + "other"
  std::vector<std::string> drop;  // scalar columns left out (names of pcnc_csv.h, not pose)
};

// Throws core::Error when `drop` names an unknown or a pose column.
void ValidateFeatureConfig(const FeatureConfig& c);

// ADE20K classes of the one-hot location encoding: none (-1), road, sidewalk, person, car; any
// other class index goes to a sixth "other" slot.
constexpr int kLocationClasses[] = {-1, 6, 11, 12, 20};
constexpr int kNumLocationSlots = 6;

// 50 (Table II), 51 with state; fewer / more with the options beyond the paper.
int FeatureDim(const FeatureConfig& c);

// Writes FeatureDim(config) floats to `out`: [pose; n_group .. e_angle; e_loc; state], the state
// always last. Never produces NaN.
void AssembleFt(const PcncRow& row, const FeatureConfig& config, float* out);

// Table II normalisation of measured quantities into the PCNC CSV encoding (what the reference
// extractor writes and what `p2cws extract` must write for a site's own video).
struct PcncEncoding {
  float ped_speed_norm_mps = 5.f;       // Table II: s_pedestrian / 5
  float vehicle_dist_scale_m = 10.f;    // Table II factor 10, as exp(-d / 10 m) like the reference
  float vehicle_speed_norm_mps = 10.f;  // Table II: s_vehicle / 10
  float crosswalk_dist_scale_m = 10.f;  // Table II factor 10, as exp(-d / 10 m)
};

// Measured quantities of the `metric` feature mode (features/feature_values.h).

// Encodes one measurement as a CSV row (missing angles stay NaN, as in the released data).
PcncRow EncodePcncRow(const PedestrianMeasurement& m, const PcncEncoding& enc = {});
// The same encoding in double precision (what `p2cws extract` writes).
features::FeatureValues EncodeFeatureValues(const PedestrianMeasurement& m,
                                            const PcncEncoding& enc = {});
// A row of model input values from double-precision feature values (float, NaN kept).
PcncRow ToPcncRow(int64_t frame, const features::FeatureValues& v, int crossing);

}  // namespace p2cws::features
