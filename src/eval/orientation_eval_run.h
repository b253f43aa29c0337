// The whole orientation evaluation behind `p2cws eval orientation` (paper Sec. VI-A, Table IV;
// docs/ORIENTATION.md): load a labelled list (a list CSV, a TUD .al or a TUD folder), run the
// orientation step (crop -> BlazePose -> eq. (4) -> the paper's angle) on every person, score
// Acc 22.5 / Acc 45 / MAE, time the step at each thread count, and write Fig. 8 as PNGs and an
// optional per-person CSV.
//
// Calibration (beyond the paper, Sec. VII-A): `calibrate` fits a sign / offset / camera pitch on
// a different labelled list, `save_calibration` keeps it, `calibration` applies a saved one; the
// raw and the calibrated figures are both reported. Fitting and scoring on the same list is
// refused: the same file, the same content, or any shared person (image + box).
//
// Contract: RunOrientationEvaluation() logs what it loaded and every miss (spdlog), writes the
// files it was asked for, and returns the figures; printing them is the caller's. The floors
// (min_acc45, max_mae) do not throw: a result below them lists why in `floor_failures`.
// Errors: core::Error for bad options, unreadable or malformed lists, a calibration fitted on
// the scored list, or an output file that cannot be written; the messages name the
// command-line flag (e.g. "--threads: ...") or the file, since these options are the command's.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/orientation_eval.h"

namespace p2cws::eval {

// Table IV, "Ours", on the 309 TUD test people.
struct PaperTableIv {
  static constexpr double kAcc22_5 = 54.1, kAcc45 = 89.3, kMaeDeg = 23.4, kFps = 100.53;
};

// The options of `p2cws eval orientation`, one field per flag, with the flags' defaults.
struct OrientationEvalOptions {
  std::string list, tud;    // exactly one: a list CSV (or a TUD .al), or a TUD folder
  std::string calibrate;    // fit on this list (CSV, .al, or TUD folder: its validate split)
  std::string calibration;  // apply this saved calibration JSON (excludes `calibrate`)
  std::string save_calibration;
  std::string plots = "out/orientation";  // folder for the PNGs (created)
  bool no_plots = false;
  std::string per_person;        // CSV of every person's result; empty: none
  std::string variant = "full";  // BlazePose lite | full | heavy
  std::string fit = "sign,offset,pitch";
  std::string threads = "1,2";  // thread counts to time the step at; the first scores
  float min_pose_score = 0.5f;
  double miss_error_deg = 90;  // MAE contribution of a miss
  int tud_sign = 1;            // paper = sign * Hara + offset (1 or -1)
  double tud_offset_deg = 0;
  bool tud_bins_only = false;           // score against TUD's 8 bins instead of Hara's angles
  int min_camera_people = 8;            // per-camera calibration from this many people
  double min_acc45 = -1, max_mae = -1;  // floors on the (calibrated) figures; < 0: none
};

// The orientation step (crop + pose + angle) timed at one thread count.
struct OrientationStepTiming {
  int threads = 0;
  int people = 0;      // people timed (images readable, box inside)
  double seconds = 0;  // summed over them
  double Fps() const { return seconds > 0 ? people / seconds : 0; }
};

struct OrientationEvalResult {
  std::string source;  // the scored list (the TUD .al for a folder)
  bool tud = false;    // the scored list is TUD's: the paper's Table IV row applies
  std::string pose_variant;
  double miss_error_deg = 90;
  OrientationScore raw;                        // the paper's axis
  std::optional<OrientationScore> calibrated;  // with `calibration`
  std::optional<CalibrationSet> calibration;   // fitted (`calibrate`) or loaded
  std::vector<OrientationStepTiming> timings;  // one per thread count, in the given order
  std::vector<std::string> plots;              // PNGs written
  std::vector<std::string> floor_failures;     // e.g. "Acc 45 61.0 % is below --min-acc45 70.0"

  // What `--json` prints: the raw metrics (rounded to 0.001), fps (of the last thread count),
  // fps_by_threads, source, pose_variant, miss_error_deg, calibrated{...}, paper_table_iv (TUD
  // only), plots.
  nlohmann::ordered_json ToJson() const;
};

OrientationEvalResult RunOrientationEvaluation(const OrientationEvalOptions& options);

}  // namespace p2cws::eval
