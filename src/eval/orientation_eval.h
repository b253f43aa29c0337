// Scoring and calibration of orientation angles (paper Sec. VI-A metrics, Table IV).
//
// Circular error:  e = min(|d|, 360 - |d|) with d = (estimate - truth) mod 360, in [0, 180].
// Accuracy D:      100 * (#people with e <= D) / N   (percent, as Table IV prints it).
// MAE:             mean e over all N people.
// A person without an estimate (no pose, box outside the image, unreadable image) is a miss: it
// stays in N, never counts as correct, and adds `miss_error_deg` to the MAE (default 90, the
// expected error of a uniformly random guess). `mae_found_deg` is the MAE over the estimated
// people only, for comparison with methods that always answer.
//
// Calibration ("go beyond the paper's axis problem", Sec. VII-A): the paper suspects its angle
// axis differs from TUD's. AngleCalibration maps a world-frame direction to a corrected paper
// angle in three steps — (1) undo a camera pitch: rotate the direction about the x axis by
// `pitch_deg` (camera looking down by that much) so the ground plane is horizontal again;
// (2) take the paper angle; (3) angle' = sign * angle + offset_deg. It is fitted on a labelled
// list that must not be the scored one (the CLI enforces that).
#pragma once

#include <map>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <vector>

namespace p2cws::eval {

// min(|a - b|, 360 - |a - b|) after wrapping; degrees in [0, 180].
double CircularErrorDeg(double a_deg, double b_deg);

struct ScoreConfig {
  double miss_error_deg = 90.0;                       // MAE contribution of a miss
  std::vector<double> thresholds_deg = {22.5, 45.0};  // accuracy thresholds (Table IV)
};

struct OrientationScore {
  int people = 0;     // N: every labelled person, misses included
  int estimated = 0;  // people with an estimate
  int misses = 0;
  std::vector<double> accuracy_pct;  // per ScoreConfig::thresholds_deg
  double mae_deg = 0;                // misses count miss_error_deg
  double mae_found_deg = 0;          // over estimated people only (NaN when none)
  double median_deg = 0;             // over estimated people (NaN when none)
  double max_deg = 0, min_deg = 0;   // over estimated people (NaN when none)
  std::vector<double> errors_deg;    // per person, NaN for a miss (same order as the input)
};

// `estimate[i]` is the angle for person i or nullopt for a miss; `truth[i]` its ground truth.
// Throws core::Error when the sizes differ.
OrientationScore ScoreOrientation(const std::vector<std::optional<double>>& estimate,
                                  const std::vector<double>& truth, const ScoreConfig& config = {});

// --- Calibration -------------------------------------------------------------------------------

struct AngleCalibration {
  int sign = 1;                   // +1 or -1 (a mirrored angle axis)
  double offset_deg = 0;          // added after the sign
  double pitch_deg = 0;           // camera pitch undone before the angle (positive: looking down)
  int fitted_people = 0;          // how many people it was fitted on (0: identity / not fitted)
  double fitted_mae_deg = 0;      // MAE on the fitting list after calibration
  double fitted_raw_mae_deg = 0;  // ... and before
};

// The calibrated paper angle of a world-frame direction (steps 1-3 above). nullopt when the
// direction has no horizontal component after the pitch correction.
std::optional<double> CalibratedAngleDeg(const cv::Point3d& direction_world,
                                         const AngleCalibration& c);

struct CalibrationFitConfig {
  bool fit_sign = true;  // try the mirrored axis too
  bool fit_offset = true;
  bool fit_pitch = false;  // grid search of the camera pitch
  double pitch_min_deg = -30, pitch_max_deg = 60, pitch_step_deg = 1;
  double offset_step_deg = 0.5;  // grid step of the MAE-minimising offset search
  int min_people = 3;            // fewer labelled people: refuse to fit
};

// Fits the calibration minimising the MAE (circular error) on (direction, truth) pairs.
// Throws core::Error when fewer than min_people pairs are given.
AngleCalibration FitCalibration(const std::vector<cv::Point3d>& direction_world,
                                const std::vector<double>& truth_deg,
                                const CalibrationFitConfig& config);

// A calibration file: one global calibration and optional per-camera ones (keys as the dataset
// loaders name cameras), plus what it was fitted on, so that scoring can refuse to use it on
// the same list. Stored as JSON (docs/ORIENTATION.md shows an example).
struct CalibrationSet {
  AngleCalibration global;
  std::map<std::string, AngleCalibration> per_camera;
  std::string fitted_on;                        // the list file as given
  std::string fitted_on_content_hash;           // FNV-1a 64 of the list file bytes, hex
  std::vector<std::string> fitted_sample_keys;  // SampleKey() of every fitting person

  const AngleCalibration& For(const std::string& camera) const;
};

void SaveCalibration(const CalibrationSet& set, const std::string& path);
// Throws core::Error naming the file and the field on a missing or malformed file.
CalibrationSet LoadCalibration(const std::string& path);

// FNV-1a 64-bit hash of a file's bytes as 16 hex digits; throws core::Error if unreadable.
std::string FileContentHash(const std::string& path);

}  // namespace p2cws::eval
