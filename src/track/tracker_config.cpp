// TrackerConfig from YAML, with validation that names the key and the line.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/yaml_file.h"
#include "track/tracker.h"

namespace p2cws::track {
namespace {

// One key's value with where it came from, for messages.
struct Entry {
  std::string path;  // e.g. "tracker.vehicle.max_age"
  YAML::Node value;
};
using Entries = std::map<std::string, Entry>;  // key (e.g. "max_age", "kalman.process_var")

std::string Where(const std::string& path, const YAML::Node& node) {
  std::string s = path;
  const YAML::Mark m = node.Mark();
  if (m.line >= 0) s += " (line " + std::to_string(m.line + 1) + ")";
  return s;
}

[[noreturn]] void Fail(const Entry& e, const std::string& what) {
  throw core::Error(Where(e.path, e.value) + ": " + what);
}

template <typename T>
T As(const Entry& e, const char* type_name) {
  if (!e.value.IsScalar()) Fail(e, std::string("expected ") + type_name);
  try {
    return e.value.as<T>();
  } catch (const YAML::Exception&) {
    Fail(e, std::string("expected ") + type_name + ", got '" + e.value.Scalar() + "'");
  }
}

const std::vector<std::string>& KalmanKeys() {
  static const std::vector<std::string> keys = {"init_var",
                                                "init_rate_var",
                                                "process_var",
                                                "process_rate_var",
                                                "process_area_rate_var",
                                                "measurement_pos_var",
                                                "measurement_shape_var"};
  return keys;
}

double* KalmanField(KalmanBoxConfig& k, const std::string& key) {
  if (key == "init_var") return &k.init_var;
  if (key == "init_rate_var") return &k.init_rate_var;
  if (key == "process_var") return &k.process_var;
  if (key == "process_rate_var") return &k.process_rate_var;
  if (key == "process_area_rate_var") return &k.process_area_rate_var;
  if (key == "measurement_pos_var") return &k.measurement_pos_var;
  if (key == "measurement_shape_var") return &k.measurement_shape_var;
  return nullptr;
}

const char* kTopKeys[] = {"algorithm",
                          "frame_rate_hz",
                          "iou_threshold",
                          "max_age",
                          "min_hits",
                          "high_score",
                          "low_score",
                          "new_track_score",
                          "tentative_start_score",
                          "low_iou_threshold",
                          "tentative_iou_threshold",
                          "confirm_first_update",
                          "kalman"};

std::string AllowedKeys(bool with_groups) {
  std::string s;
  for (const char* k : kTopKeys) s += std::string(s.empty() ? "" : ", ") + k;
  if (with_groups) s += ", pedestrian, vehicle";
  return s;
}

// Flattens one YAML map of tracker keys into `out` (later calls override earlier ones).
void Collect(const YAML::Node& node, const std::string& path, bool with_groups, Entries* out,
             std::map<std::string, Entry>* groups) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(Where(path, node) + ": expected a map of tracker settings");
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, path);
    const std::string key_path = path + "." + key;
    if (with_groups && (key == "pedestrian" || key == "vehicle")) {
      (*groups)[key] = {key_path, kv.second};
      continue;
    }
    if (key == "kalman") {
      if (kv.second.IsNull()) continue;
      if (!kv.second.IsMap()) throw core::Error(Where(key_path, kv.second) + ": expected a map");
      for (const auto& kk : kv.second) {
        const std::string sub = core::KeyText(kk.first, key_path);
        if (std::find(KalmanKeys().begin(), KalmanKeys().end(), sub) == KalmanKeys().end()) {
          std::string allowed;
          for (const auto& k : KalmanKeys()) allowed += (allowed.empty() ? "" : ", ") + k;
          throw core::Error(Where(key_path + "." + sub, kk.first) +
                            ": unknown key (allowed: " + allowed + ")");
        }
        (*out)["kalman." + sub] = {key_path + "." + sub, kk.second};
      }
      continue;
    }
    if (std::find(std::begin(kTopKeys), std::end(kTopKeys), key) == std::end(kTopKeys)) {
      throw core::Error(Where(key_path, kv.first) +
                        ": unknown key (allowed: " + AllowedKeys(with_groups) + ")");
    }
    (*out)[key] = {key_path, kv.second};
  }
}

TrackerConfig FromEntries(const Entries& entries, const std::string& path) {
  TrackerConfig c;
  if (const auto it = entries.find("algorithm"); it != entries.end()) {
    const std::string name = As<std::string>(it->second, "a string");
    if (name == "sort") {
      c = SortTrackerConfig();
    } else if (name != "default") {
      Fail(it->second, "unknown algorithm '" + name + "' (allowed: sort, default)");
    }
  }
  auto check_range = [](const Entry& e, double v, double lo, double hi, const char* what) {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream s;
      s << "must be " << what << ", got " << e.value.Scalar();
      Fail(e, s.str());
    }
  };
  for (const auto& [key, e] : entries) {
    if (key == "algorithm") continue;
    if (key.rfind("kalman.", 0) == 0) {
      const double v = As<double>(e, "a number");
      check_range(e, v, 1e-12, 1e12, "a positive variance");
      *KalmanField(c.kalman, key.substr(7)) = v;
    } else if (key == "frame_rate_hz") {
      c.frame_rate_hz = As<double>(e, "a number");
      check_range(e, c.frame_rate_hz, 0.01, 1000.0, "in [0.01, 1000] Hz");
    } else if (key == "max_age" || key == "min_hits") {
      const int v = As<int>(e, "an integer");
      check_range(e, v, 0, 1'000'000, "an integer in [0, 1000000]");
      (key == "max_age" ? c.max_age : c.min_hits) = v;
    } else if (key == "confirm_first_update") {
      c.confirm_first_update = As<bool>(e, "true or false");
    } else {
      const float v = As<float>(e, "a number");
      if (key == "iou_threshold" || key == "low_iou_threshold" ||
          key == "tentative_iou_threshold") {
        check_range(e, v, 1e-6, 1.0, "an IoU in (0, 1]");
      } else {
        check_range(e, v, 0.0, 1.0, "a score in [0, 1]");
      }
      if (key == "iou_threshold") c.iou_threshold = v;
      if (key == "low_iou_threshold") c.low_iou_threshold = v;
      if (key == "tentative_iou_threshold") c.tentative_iou_threshold = v;
      if (key == "high_score") c.high_score = v;
      if (key == "low_score") c.low_score = v;
      if (key == "new_track_score") c.new_track_score = v;
      if (key == "tentative_start_score") c.tentative_start_score = v;
    }
  }
  ValidateTrackerConfig(c, path);
  return c;
}

}  // namespace

void ValidateTrackerConfig(const TrackerConfig& c, const std::string& path) {
  auto fail = [&path](const std::string& key, const std::string& what) {
    throw core::Error(path + "." + key + ": " + what);
  };
  auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  if (!in(c.frame_rate_hz, 0.01, 1000.0)) fail("frame_rate_hz", "must be in [0.01, 1000] Hz");
  if (!in(c.iou_threshold, 1e-6, 1.0)) fail("iou_threshold", "must be in (0, 1]");
  if (!in(c.low_iou_threshold, 1e-6, 1.0)) fail("low_iou_threshold", "must be in (0, 1]");
  if (!in(c.tentative_iou_threshold, 1e-6, 1.0)) {
    fail("tentative_iou_threshold", "must be in (0, 1]");
  }
  if (c.max_age < 0) fail("max_age", "must be >= 0");
  if (c.min_hits < 0) fail("min_hits", "must be >= 0");
  if (!in(c.high_score, 0.0, 1.0)) fail("high_score", "must be in [0, 1]");
  if (!in(c.low_score, 0.0, 1.0)) fail("low_score", "must be in [0, 1]");
  if (!in(c.new_track_score, 0.0, 1.0)) fail("new_track_score", "must be in [0, 1]");
  if (c.low_score > c.high_score) fail("low_score", "must not exceed high_score");
  if (c.new_track_score < c.high_score) {
    fail("new_track_score", "must be >= high_score (only high-score detections start tracks)");
  }
  if (c.tentative_start_score >= 0 &&
      (c.tentative_start_score < c.high_score || c.tentative_start_score > c.new_track_score)) {
    fail("tentative_start_score", "must be in [high_score, new_track_score] (or < 0: off)");
  }
  const double k[] = {c.kalman.init_var,
                      c.kalman.init_rate_var,
                      c.kalman.process_var,
                      c.kalman.process_rate_var,
                      c.kalman.process_area_rate_var,
                      c.kalman.measurement_pos_var,
                      c.kalman.measurement_shape_var};
  for (size_t i = 0; i < KalmanKeys().size(); ++i) {
    if (!(k[i] > 0) || !std::isfinite(k[i])) fail("kalman." + KalmanKeys()[i], "must be > 0");
  }
}

TrackerConfig LoadTrackerConfig(const YAML::Node& node, const std::string& path) {
  Entries entries;
  Collect(node, path, false, &entries, nullptr);
  return FromEntries(entries, path);
}

MultiClassTrackerConfig LoadMultiClassTrackerConfig(const YAML::Node& node,
                                                    const std::string& path) {
  Entries base;
  std::map<std::string, Entry> groups;
  Collect(node, path, true, &base, &groups);
  auto group = [&](const char* name) {
    Entries merged = base;
    if (const auto it = groups.find(name); it != groups.end()) {
      Entries over;
      Collect(it->second.value, it->second.path, false, &over, nullptr);
      for (auto& [k, e] : over) merged[k] = e;
    }
    return FromEntries(merged, path + "." + name);
  };
  MultiClassTrackerConfig c;
  c.pedestrian = group("pedestrian");
  c.vehicle = group("vehicle");
  return c;
}

}  // namespace p2cws::track
