#include "eval/orientation_eval.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "orientation/orientation.h"

namespace p2cws::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegToRad = M_PI / 180.0;
constexpr const char* kCalibrationFormat = "p2cws-orientation-calibration";

double Mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// Undo a camera pitch: the camera looks down by `pitch_deg`, so its optical axis is
// (0, sin p, cos p) and its y axis (0, cos p, -sin p) in a gravity-aligned frame (y down).
cv::Point3d UnpitchDirection(const cv::Point3d& d, double pitch_deg) {
  if (pitch_deg == 0) return d;
  const double p = pitch_deg * kDegToRad, c = std::cos(p), s = std::sin(p);
  return {d.x, c * d.y + s * d.z, -s * d.y + c * d.z};
}

// MAE of (sign * angle + offset) against truth.
double MaeWith(const std::vector<double>& angle, const std::vector<double>& truth, int sign,
               double offset) {
  double sum = 0;
  for (size_t i = 0; i < angle.size(); ++i) {
    sum += CircularErrorDeg(sign * angle[i] + offset, truth[i]);
  }
  return sum / static_cast<double>(angle.size());
}

// The offset minimising the MAE for a fixed sign: a coarse grid, then refinement around the
// best cell (the circular MAE is piecewise linear in the offset, so a fine grid is enough).
double BestOffset(const std::vector<double>& angle, const std::vector<double>& truth, int sign,
                  double step, double* best_mae) {
  double best = 0, best_err = std::numeric_limits<double>::infinity();
  for (double o = 0; o < 360.0; o += step) {
    const double e = MaeWith(angle, truth, sign, o);
    if (e < best_err - 1e-12) best_err = e, best = o;
  }
  const double fine = step / 20.0;
  for (double o = best - step; o <= best + step; o += fine) {
    const double e = MaeWith(angle, truth, sign, o);
    if (e < best_err - 1e-12) best_err = e, best = o;
  }
  *best_mae = best_err;
  best = orientation::WrapDeg(best);
  return best > 180.0 ? best - 360.0 : best;  // report offsets in (-180, 180]
}

nlohmann::json ToJson(const AngleCalibration& c) {
  return {{"sign", c.sign},
          {"offset_deg", c.offset_deg},
          {"pitch_deg", c.pitch_deg},
          {"fitted_people", c.fitted_people},
          {"fitted_mae_deg", c.fitted_mae_deg},
          {"fitted_raw_mae_deg", c.fitted_raw_mae_deg}};
}

AngleCalibration CalibrationFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw core::Error(where + ": expected an object");
  AngleCalibration c;
  auto number = [&](const char* key, double fallback) {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_number()) throw core::Error(where + "." + key + ": expected a number");
    return j[key].get<double>();
  };
  const double sign = number("sign", 1);
  if (sign != 1 && sign != -1) throw core::Error(where + ".sign: must be 1 or -1");
  c.sign = static_cast<int>(sign);
  c.offset_deg = number("offset_deg", 0);
  c.pitch_deg = number("pitch_deg", 0);
  if (!std::isfinite(c.offset_deg)) throw core::Error(where + ".offset_deg: not finite");
  if (!(c.pitch_deg > -90 && c.pitch_deg < 90)) {
    throw core::Error(where + ".pitch_deg: must be in (-90, 90)");
  }
  c.fitted_people = static_cast<int>(number("fitted_people", 0));
  c.fitted_mae_deg = number("fitted_mae_deg", 0);
  c.fitted_raw_mae_deg = number("fitted_raw_mae_deg", 0);
  return c;
}

}  // namespace

double CircularErrorDeg(double a_deg, double b_deg) {
  const double d = std::fabs(orientation::WrapDeg(a_deg) - orientation::WrapDeg(b_deg));
  return std::min(d, 360.0 - d);
}

OrientationScore ScoreOrientation(const std::vector<std::optional<double>>& estimate,
                                  const std::vector<double>& truth, const ScoreConfig& config) {
  if (estimate.size() != truth.size()) {
    throw core::Error("ScoreOrientation: " + std::to_string(estimate.size()) + " estimates for " +
                      std::to_string(truth.size()) + " ground-truth angles");
  }
  OrientationScore s;
  s.people = static_cast<int>(truth.size());
  s.errors_deg.assign(truth.size(), kNaN);
  std::vector<int> correct(config.thresholds_deg.size(), 0);
  std::vector<double> found;
  double sum_all = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!estimate[i] || !std::isfinite(*estimate[i]) || !std::isfinite(truth[i])) {
      ++s.misses;
      sum_all += config.miss_error_deg;
      continue;
    }
    const double e = CircularErrorDeg(*estimate[i], truth[i]);
    s.errors_deg[i] = e;
    found.push_back(e);
    sum_all += e;
    for (size_t k = 0; k < config.thresholds_deg.size(); ++k) {
      if (e <= config.thresholds_deg[k]) ++correct[k];
    }
  }
  s.estimated = static_cast<int>(found.size());
  for (int c : correct) {
    s.accuracy_pct.push_back(s.people > 0 ? 100.0 * c / s.people : kNaN);
  }
  s.mae_deg = s.people > 0 ? sum_all / s.people : kNaN;
  s.mae_found_deg = Mean(found);
  if (found.empty()) {
    s.median_deg = s.max_deg = s.min_deg = kNaN;
  } else {
    std::vector<double> sorted = found;
    std::sort(sorted.begin(), sorted.end());
    const size_t n = sorted.size();
    s.median_deg = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    s.min_deg = sorted.front();
    s.max_deg = sorted.back();
  }
  return s;
}

std::optional<double> CalibratedAngleDeg(const cv::Point3d& direction_world,
                                         const AngleCalibration& c) {
  const auto a = orientation::PaperAngleDeg(UnpitchDirection(direction_world, c.pitch_deg));
  if (!a) return std::nullopt;
  return orientation::WrapDeg(c.sign * *a + c.offset_deg);
}

AngleCalibration FitCalibration(const std::vector<cv::Point3d>& direction_world,
                                const std::vector<double>& truth_deg,
                                const CalibrationFitConfig& config) {
  if (direction_world.size() != truth_deg.size()) {
    throw core::Error("FitCalibration: directions and ground truth differ in size");
  }
  if (static_cast<int>(direction_world.size()) < config.min_people) {
    throw core::Error("calibration needs at least " + std::to_string(config.min_people) +
                      " people with an estimate; got " + std::to_string(direction_world.size()));
  }
  if (!(config.offset_step_deg > 0) || !(config.pitch_step_deg > 0)) {
    throw core::Error("calibration: grid steps must be positive");
  }
  AngleCalibration best;
  best.fitted_people = static_cast<int>(direction_world.size());
  double best_mae = std::numeric_limits<double>::infinity();
  auto angles_at = [&](double pitch) {
    std::vector<double> a(direction_world.size(), 0.0);
    for (size_t i = 0; i < a.size(); ++i) {
      a[i] = orientation::PaperAngleDeg(UnpitchDirection(direction_world[i], pitch)).value_or(0.0);
    }
    return a;
  };
  {
    const auto raw = angles_at(0);
    best.fitted_raw_mae_deg = MaeWith(raw, truth_deg, 1, 0);
  }
  std::vector<double> pitches = {0.0};
  if (config.fit_pitch) {
    pitches.clear();
    for (double p = config.pitch_min_deg; p <= config.pitch_max_deg + 1e-9;
         p += config.pitch_step_deg) {
      pitches.push_back(p);
    }
  }
  for (double pitch : pitches) {
    const auto angle = angles_at(pitch);
    for (int sign : {1, -1}) {
      if (sign == -1 && !config.fit_sign) continue;
      double mae = 0, offset = 0;
      if (config.fit_offset) {
        offset = BestOffset(angle, truth_deg, sign, config.offset_step_deg, &mae);
      } else {
        mae = MaeWith(angle, truth_deg, sign, 0);
      }
      // Prefer the simpler model on ties: pitch 0 and sign +1 are tried first.
      if (mae < best_mae - 1e-9) {
        best_mae = mae;
        best.sign = sign;
        best.offset_deg = offset;
        best.pitch_deg = pitch;
      }
    }
  }
  best.fitted_mae_deg = best_mae;
  return best;
}

const AngleCalibration& CalibrationSet::For(const std::string& camera) const {
  const auto it = per_camera.find(camera);
  return it != per_camera.end() ? it->second : global;
}

void SaveCalibration(const CalibrationSet& set, const std::string& path) {
  nlohmann::ordered_json j;
  j["format"] = kCalibrationFormat;
  j["version"] = 1;
  j["convention"] =
      "angle' = sign * paper_angle(unpitch(direction, pitch_deg)) + offset_deg (degrees)";
  j["fitted_on"] = set.fitted_on;
  j["fitted_on_content_hash"] = set.fitted_on_content_hash;
  j["global"] = ToJson(set.global);
  nlohmann::ordered_json cams = nlohmann::ordered_json::object();
  for (const auto& [name, c] : set.per_camera) cams[name] = ToJson(c);
  j["per_camera"] = cams;
  j["fitted_sample_keys"] = set.fitted_sample_keys;
  std::ofstream out(path);
  if (!out) throw core::Error("calibration: cannot write '" + path + "'");
  out << j.dump(2) << "\n";
  if (!out) throw core::Error("calibration: error while writing '" + path + "'");
}

CalibrationSet LoadCalibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error("calibration file '" + path + "' not found or unreadable");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw core::Error("calibration file '" + path + "': not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", std::string()) != kCalibrationFormat) {
    throw core::Error("calibration file '" + path + "': \"format\" is not \"" + kCalibrationFormat +
                      "\"");
  }
  if (!j.contains("global")) throw core::Error(path + ": missing \"global\"");
  CalibrationSet set;
  set.global = CalibrationFromJson(j["global"], path + ": global");
  if (j.contains("per_camera")) {
    if (!j["per_camera"].is_object()) throw core::Error(path + ": per_camera: expected an object");
    for (const auto& [name, c] : j["per_camera"].items()) {
      set.per_camera[name] = CalibrationFromJson(c, path + ": per_camera." + name);
    }
  }
  auto str = [&](const char* key) {
    if (!j.contains(key)) return std::string();
    if (!j[key].is_string()) throw core::Error(path + ": " + key + ": expected a string");
    return j[key].get<std::string>();
  };
  set.fitted_on = str("fitted_on");
  set.fitted_on_content_hash = str("fitted_on_content_hash");
  if (j.contains("fitted_sample_keys")) {
    if (!j["fitted_sample_keys"].is_array()) {
      throw core::Error(path + ": fitted_sample_keys: expected an array of strings");
    }
    for (const auto& k : j["fitted_sample_keys"]) {
      if (!k.is_string()) throw core::Error(path + ": fitted_sample_keys: expected strings");
      set.fitted_sample_keys.push_back(k.get<std::string>());
    }
  }
  return set;
}

std::string FileContentHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error("cannot read '" + path + "' to hash it");
  uint64_t h = 14695981039346656037ULL;  // FNV-1a 64 offset basis (0xcbf29ce484222325)
  char buf[1 << 14];
  while (in) {
    in.read(buf, sizeof buf);
    const std::streamsize n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) {
      h ^= static_cast<unsigned char>(buf[i]);
      h *= 1099511628211ULL;  // FNV prime
    }
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

}  // namespace p2cws::eval
