// PCNC feature rows (the paper's released intention dataset, Table II) and their CSV format.
//
// Contract
//   Inputs : a CSV with a header naming at least `video, ped_id, frame, pose_0_x .. pose_13_z,
//            n_group, p_speed, v_dist, v_angle, v_speed, e_dist, e_angle, e_loc, crossing`, in any
//            order (pandas' unnamed index column and other extra columns are ignored).
//   Outputs: one PcncTrack per (video, ped_id), rows in file order, frames strictly increasing.
//   Missing: an empty cell (or `nan`) in a feature column is kept as NaN here; what a model sees
//            instead is FeatureConfig::missing_value (feature_vector.h). `video`, `ped_id`,
//            `frame` and `crossing` may not be missing.
//   Errors : core::Error naming the file, the line (1-based, the header is line 1) and the column:
//            missing columns, text in numeric cells, a wrong field count, non-integer frames,
//            frames that go backwards, crossing not 0/1.
//
// Column meanings (values as the reference extractor writes them, see docs/INTENTION.md):
//   pose_j_{x,y,z}  14 joints of the VIBE/SMPL 3D pose, body-centred normalised space, y down;
//                   j = 0..13: R shoulder, R elbow, R wrist, L shoulder, L elbow, L wrist,
//                   R hip, R knee, R ankle, L hip, L knee, L ankle, R eye, L eye (OpenPose
//                   BODY_25 indices 2-7, 9-16; see docs/INTENTION.md for how this was checked).
//   n_group  pedestrians within the 5 m group circle (raw count)
//   p_speed  pedestrian speed / 5 m/s
//   v_dist   exp(-d / 10 m) to the closest vehicle (0 = none), v_angle 1 - cos, v_speed / 10 m/s
//   e_dist   exp(-d / 10 m) to the closest crosswalk entrance, e_angle 1 - cos
//   e_loc    ADE20K class index under the feet (-1 = none), crossing 1 = in the road region now.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "features/feature_values.h"

namespace p2cws::features {

constexpr int kNumPoseValues = 42;  // 14 joints x (x, y, z)
// Feature columns in CSV (= F_t) order: 42 pose values, then these eight scalars.
constexpr int kColNGroup = 42;
constexpr int kColPSpeed = 43;
constexpr int kColVDist = 44;
constexpr int kColVAngle = 45;
constexpr int kColVSpeed = 46;
constexpr int kColEDist = 47;
constexpr int kColEAngle = 48;
constexpr int kColELoc = 49;
constexpr int kNumFeatureColumns = 50;
static_assert(kColNGroup == features::kFeatNGroup && kColELoc == features::kFeatELoc &&
                  kNumFeatureColumns == features::kNumFeatureValues,
              "PCNC columns and features::FeatureValues share one layout");

// "pose_3_y", "v_dist", ... for feature column i in [0, kNumFeatureColumns).
const std::string& FeatureColumnName(int i);

struct PcncRow {
  int64_t frame = 0;                               // frame number in the 30 fps source video
  std::array<float, kNumFeatureColumns> values{};  // CSV order; NaN = missing cell
  int crossing = 0;  // current state: 1 = crossing (in the road / crosswalk region)
};

struct PcncTrack {
  std::string source;         // file it was read from ("" when built in memory)
  std::string video;          // `video` column as written (e.g. "41")
  std::string ped_id;         // `ped_id` column as written
  std::vector<PcncRow> rows;  // strictly increasing frame

  // Frames covered, first to last inclusive (0 for an empty track).
  int64_t SpanFrames() const {
    return rows.empty() ? 0 : rows.back().frame - rows.front().frame + 1;
  }
};

// Reads one CSV; a file holds one track normally, several when (video, ped_id) changes.
std::vector<PcncTrack> ReadPcncCsv(const std::string& path);
// Reads every *.csv directly in `dir`, in file-name order (deterministic). Throws when the
// folder is missing or holds no CSV.
std::vector<PcncTrack> ReadPcncDir(const std::string& dir);
// Writes tracks in the reference layout (leading unnamed index column, NaN as an empty cell),
// floats with 9 significant digits so that Read(Write(x)) == x bit for bit.
void WritePcncCsv(const std::string& path, const std::vector<PcncTrack>& tracks);

}  // namespace p2cws::features
