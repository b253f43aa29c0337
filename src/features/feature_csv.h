// Streaming writer of feature rows in PCNC's CSV layout, for `p2cws extract` and the run
// output `features.csv`:
//   ,video,ped_id,frame,pose_0_x,...,pose_13_z,n_group,p_speed,v_dist,v_angle,v_speed,e_dist,
//   e_angle,e_loc[,crossing][,t_us]
// A leading unnamed row index as pandas writes it; NaN (an undefined or absent value) as an
// empty cell like the released CSVs; doubles in the shortest form that reads back to the same
// value (what pandas / Python's repr write), integers for n_group and e_loc.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>

#include "features/feature_values.h"

namespace p2cws::features {

struct FeatureCsvOptions {
  enum class Crossing { kNone, kEmpty, kValues };
  Crossing crossing = Crossing::kNone;  // the `crossing` column: absent, empty (to label), 0/1
  bool t_us = false;                    // a trailing `t_us` column (run output)
};

class FeatureCsvWriter {
 public:
  // Throws core::Error naming the file when it cannot be created.
  FeatureCsvWriter(const std::string& path, FeatureCsvOptions options);
  void Write(const std::string& video, const std::string& ped_id, int64_t frame,
             const features::FeatureValues& values, bool pose_present, int crossing = 0,
             int64_t t_us = 0);
  int64_t rows() const { return index_; }
  // Flushes; throws core::Error on a write failure.
  void Close();

 private:
  std::string path_;
  FeatureCsvOptions options_;
  std::ofstream out_;
  int64_t index_ = 0;
};

// Shortest decimal that parses back to exactly `v` ("0.1", "1e-07", "0.24970333654630301" ->
// "0.249703336546303").
std::string ShortestDouble(double v);

}  // namespace p2cws::features
