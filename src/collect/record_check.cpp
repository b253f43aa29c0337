#include "collect/record_check.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>

namespace p2cws::collect {
namespace {

using nlohmann::json;

// A rejection on its way out of the checks below.
struct Reject {
  std::string reason, detail;
};

const json& Need(const json& o, const char* key) {
  const auto it = o.find(key);
  if (it == o.end()) throw Reject{"missing_key", std::string("key \"") + key + "\" missing"};
  return *it;
}

std::string Where(const char* key) { return std::string("key \"") + key + "\": "; }

int64_t Integer(const json& o, const char* key) {
  const json& v = Need(o, key);
  if (v.is_number_unsigned()) {
    if (v.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      throw Reject{"bad_value", Where(key) + "out of the 64-bit range"};
    }
    return static_cast<int64_t>(v.get<uint64_t>());
  }
  if (!v.is_number_integer()) throw Reject{"wrong_type", Where(key) + "not an integer"};
  return v.get<int64_t>();
}

void CheckText(const std::string& s, const char* key, const RecordCheckConfig& c) {
  if (s.find('\0') != std::string::npos) throw Reject{"bad_value", Where(key) + "holds NUL"};
  if (s.size() > c.max_text_bytes) throw Reject{"bad_value", Where(key) + "too long"};
}

std::string Text(const json& o, const char* key, const RecordCheckConfig& c) {
  const json& v = Need(o, key);
  if (!v.is_string()) throw Reject{"wrong_type", Where(key) + "not a string"};
  std::string s = v.get<std::string>();
  CheckText(s, key, c);
  return s;
}

std::optional<std::string> OptText(const json& o, const char* key, const RecordCheckConfig& c) {
  if (Need(o, key).is_null()) return std::nullopt;
  return Text(o, key, c);
}

std::string Enum(const json& o, const char* key, std::initializer_list<const char*> values) {
  const json& v = Need(o, key);
  if (!v.is_string()) throw Reject{"wrong_type", Where(key) + "not a string"};
  std::string s = v.get<std::string>();
  for (const char* e : values) {
    if (s == e) return s;
  }
  throw Reject{"bad_value", Where(key) + "not one of the schema's values"};
}

// A number or null; `min` / `max` as in the schema (NaN cannot come out of JSON).
std::optional<double> OptNumber(const json& o, const char* key,
                                double min = -std::numeric_limits<double>::infinity(),
                                double max = std::numeric_limits<double>::infinity()) {
  const json& v = Need(o, key);
  if (v.is_null()) return std::nullopt;
  if (!v.is_number()) throw Reject{"wrong_type", Where(key) + "not a number"};
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < min || d > max) {
    throw Reject{"bad_value", Where(key) + "outside the schema's range"};
  }
  return d;
}

const std::set<std::string>& KnownKeys() {
  static const std::set<std::string> keys = {"conflict_id",
                                             "rsu_id",
                                             "camera",
                                             "crosswalk_id",
                                             "lane_id",
                                             "maneuver",
                                             "pedestrian_id",
                                             "vehicle_id",
                                             "vehicle_source",
                                             "vehicle_class",
                                             "start_unix_ms",
                                             "end_unix_ms",
                                             "max_level",
                                             "min_ttc_s",
                                             "pet_s",
                                             "min_distance_m",
                                             "vehicle_speed_mps",
                                             "pedestrian_speed_mps",
                                             "p_cross_max",
                                             "point_x_m",
                                             "point_y_m",
                                             "clip"};
  return keys;
}

core::Level LevelFromName(const std::string& s) {
  if (s == "imminent") return core::Level::kImminent;
  if (s == "warning") return core::Level::kWarning;
  return core::Level::kAdvisory;
}

analytics::ConflictRecord Parse(const json& o, const RecordCheckConfig& c) {
  analytics::ConflictRecord r;
  const int64_t id = Integer(o, "conflict_id");
  if (id < 1) throw Reject{"bad_value", Where("conflict_id") + "below 1"};
  r.conflict_id = static_cast<uint64_t>(id);
  r.rsu_id = Text(o, "rsu_id", c);
  if (r.rsu_id.empty()) throw Reject{"bad_value", Where("rsu_id") + "empty"};
  r.camera = Text(o, "camera", c);
  const bool camera_ok =
      !r.camera.empty() && std::all_of(r.camera.begin(), r.camera.end(), [](char ch) {
        return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
               ch == '_' || ch == '-';
      });
  if (!camera_ok) throw Reject{"bad_value", Where("camera") + "not [A-Za-z0-9_-]+"};
  r.crosswalk_id = OptText(o, "crosswalk_id", c);
  r.lane_id = OptText(o, "lane_id", c);
  r.maneuver = Enum(o, "maneuver", {"straight", "left", "right", "unknown"});
  r.pedestrian_id = Integer(o, "pedestrian_id");
  r.vehicle_id = Integer(o, "vehicle_id");
  r.vehicle_source = Enum(o, "vehicle_source", {"camera", "obu", "fused", "cam"});
  r.vehicle_class = Enum(o, "vehicle_class", {"car", "bus", "truck", "cyclist", "unknown"});
  r.start_unix_ms = Integer(o, "start_unix_ms");
  r.end_unix_ms = Integer(o, "end_unix_ms");
  r.max_level = LevelFromName(Enum(o, "max_level", {"advisory", "warning", "imminent"}));
  r.min_ttc_s = OptNumber(o, "min_ttc_s", 0);
  r.pet_s = OptNumber(o, "pet_s", 0);
  r.min_distance_m = OptNumber(o, "min_distance_m", 0);
  r.vehicle_speed_mps = OptNumber(o, "vehicle_speed_mps", 0);
  r.pedestrian_speed_mps = OptNumber(o, "pedestrian_speed_mps", 0);
  r.p_cross_max = OptNumber(o, "p_cross_max", 0, 1);
  r.point_x_m = OptNumber(o, "point_x_m");
  r.point_y_m = OptNumber(o, "point_y_m");
  r.clip = OptText(o, "clip", c);
  return r;
}

}  // namespace

CheckedRecord CheckConflictRecord(const std::string& payload, const RecordCheckConfig& config) {
  CheckedRecord out;
  if (payload.size() > config.max_payload_bytes) {
    out.reason = "too_large";
    out.detail = std::to_string(payload.size()) + " bytes, limit " +
                 std::to_string(config.max_payload_bytes);
    return out;
  }
  // No exceptions from the parser: a broken payload is the sender's problem, not ours. The
  // parser also rejects ill-formed UTF-8.
  const json o = json::parse(payload, nullptr, /*allow_exceptions=*/false);
  if (o.is_discarded()) {
    out.reason = "not_json";
    out.detail = "not a JSON document (or not UTF-8)";
    return out;
  }
  if (!o.is_object()) {
    out.reason = "not_object";
    out.detail = std::string("a JSON ") + o.type_name() + ", not an object";
    return out;
  }
  try {
    out.record = Parse(o, config);
  } catch (const Reject& r) {
    out.reason = r.reason;
    out.detail = r.detail;
    return out;
  }
  for (const auto& item : o.items()) {
    if (KnownKeys().count(item.key()) == 0) out.unknown_keys = true;
  }
  return out;
}

}  // namespace p2cws::collect
