// EngineConfig: validation, the YAML loader and the level thresholds.
#include "warn/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/yaml_file.h"

namespace p2cws::warn {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One parameter: its key, where it lives in the struct, and its valid range (inclusive; a
// lower bound of 0 with `positive` excludes 0).
struct Param {
  const char* key;
  double* number = nullptr;
  int* integer = nullptr;
  bool* flag = nullptr;
  double min = 0, max = kInf;
  bool positive = false;
};

std::vector<Param> Params(EngineConfig& c) {
  return {
      {"horizon_s", &c.horizon_s, nullptr, nullptr, 0, 60, true},
      {"step_s", &c.step_s, nullptr, nullptr, 0.001, 1, true},
      {"p_enter", &c.p_enter, nullptr, nullptr, 0, 1},
      {"p_cross_horizon_s", &c.p_cross_horizon_s, nullptr, nullptr, 0, 60, true},
      {"start_speed_mps", &c.start_speed_mps, nullptr, nullptr, 0, 10, true},
      {"standing_speed_mps", &c.standing_speed_mps, nullptr, nullptr, 0, 5},
      {"moving_chi2", &c.moving_chi2, nullptr, nullptr, 0, 100},
      {"approach_sigmas", &c.approach_sigmas, nullptr, nullptr, 0, 10},
      {"crosswalk_near_m", &c.crosswalk_near_m, nullptr, nullptr, 0, 50},
      {"pedestrian_radius_m", &c.pedestrian_radius_m, nullptr, nullptr, 0, 5},
      {"vehicle_length_m", &c.vehicle_length_m, nullptr, nullptr, 0, 30, true},
      {"vehicle_width_m", &c.vehicle_width_m, nullptr, nullptr, 0, 10, true},
      {"lane_margin_m", &c.lane_margin_m, nullptr, nullptr, 0, 10},
      {"lane_max_heading_deg", &c.lane_max_heading_deg, nullptr, nullptr, 0, 180},
      {"min_vehicle_speed_mps", &c.min_vehicle_speed_mps, nullptr, nullptr, 0, 10},
      {"max_accel_mps2", &c.max_accel_mps2, nullptr, nullptr, 0, 20},
      {"max_decel_mps2", &c.max_decel_mps2, nullptr, nullptr, 0, 20},
      {"accel_deadband_mps2", &c.accel_deadband_mps2, nullptr, nullptr, 0, 5},
      {"accel_sigmas", &c.accel_sigmas, nullptr, nullptr, 0, 10},
      {"max_accel_duration_s", &c.max_accel_duration_s, nullptr, nullptr, 0, 60},
      {"lateral_accel_mps2", &c.lateral_accel_mps2, nullptr, nullptr, 0, 20, true},
      {"turn_decel_mps2", &c.turn_decel_mps2, nullptr, nullptr, 0, 20, true},
      {"turn_decel_max_mps2", &c.turn_decel_max_mps2, nullptr, nullptr, 0, 20, true},
      {"implausible_likelihood", &c.implausible_likelihood, nullptr, nullptr, 0, 1},
      {"curve_probe_m", &c.curve_probe_m, nullptr, nullptr, 0, 50, true},
      {"maneuver_turn_deg", &c.maneuver_turn_deg, nullptr, nullptr, 0, 180, true},
      {"maneuver_p_min", &c.maneuver_p_min, nullptr, nullptr, 0, 1},
      {"indicator_hit", &c.indicator_hit, nullptr, nullptr, 0, 1, true},
      {"indicator_false", &c.indicator_false, nullptr, nullptr, 0, 1, true},
      {"yaw_rate_min_dps", &c.yaw_rate_min_dps, nullptr, nullptr, 0, 180},
      {"yaw_rate_factor", &c.yaw_rate_factor, nullptr, nullptr, 1, 100},
      {"decel_turn_factor", &c.decel_turn_factor, nullptr, nullptr, 1, 100},
      {"lateral_offset_m", &c.lateral_offset_m, nullptr, nullptr, 0, 10, true},
      {"lateral_offset_factor", &c.lateral_offset_factor, nullptr, nullptr, 1, 100},
      {"signal_reaction_s", &c.signal_reaction_s, nullptr, nullptr, 0, 10},
      {"signal_decel_mps2", &c.signal_decel_mps2, nullptr, nullptr, 0, 20, true},
      {"p_enter_red", &c.p_enter_red, nullptr, nullptr, 0, 1},
      {"walk_start_s", &c.walk_start_s, nullptr, nullptr, 0, 60},
      {"sep_m", &c.sep_m, nullptr, nullptr, 0, 10},
      {"stop_margin_m", &c.stop_margin_m, nullptr, nullptr, 0, 10},
      {"pet_serious_s", &c.pet_serious_s, nullptr, nullptr, 0, 30},
      {"pet_clear_s", &c.pet_clear_s, nullptr, nullptr, 0, 30},
      {"sep_clear_m", &c.sep_clear_m, nullptr, nullptr, 0, 20},
      {"pedestrian_on_road", nullptr, nullptr, &c.pedestrian_on_road},
      {"t_react_s", &c.t_react_s, nullptr, nullptr, 0, 10},
      {"decel_mps2", &c.decel_mps2, nullptr, nullptr, 0, 20, true},
      {"t_latency_s", &c.t_latency_s, nullptr, nullptr, 0, 10},
      {"imminent_delay_s", &c.imminent_delay_s, nullptr, nullptr, 0, 10},
      {"imminent_decel_mps2", &c.imminent_decel_mps2, nullptr, nullptr, 0, 20, true},
      {"advisory_s", &c.advisory_s, nullptr, nullptr, 0, 60},
      {"onset_ticks", nullptr, &c.onset_ticks, nullptr, 1, 100},
      {"level_down_margin_s", &c.level_down_margin_s, nullptr, nullptr, 0, 10},
      {"level_down_hold_s", &c.level_down_hold_s, nullptr, nullptr, 0, 10},
      {"clear_hold_s", &c.clear_hold_s, nullptr, nullptr, 0, 10},
      {"reissue_hz", &c.reissue_hz, nullptr, nullptr, 0, 100, true},
      {"lost_after_s", &c.lost_after_s, nullptr, nullptr, 0, 60, true},
  };
}

std::vector<Param> FilterParams(FilterConfig& f) {
  return {
      {"pedestrian_accel_psd", &f.pedestrian_accel_psd, nullptr, nullptr, 0, 1e3, true},
      {"vehicle_jerk_psd", &f.vehicle_jerk_psd, nullptr, nullptr, 0, 1e4, true},
      {"pedestrian_init_speed_sigma_mps", &f.pedestrian_init_speed_sigma_mps, nullptr, nullptr, 0,
       100, true},
      {"vehicle_init_speed_sigma_mps", &f.vehicle_init_speed_sigma_mps, nullptr, nullptr, 0, 100,
       true},
      {"vehicle_init_accel_sigma_mps2", &f.vehicle_init_accel_sigma_mps2, nullptr, nullptr, 0, 100,
       true},
      {"min_sigma_m", &f.min_sigma_m, nullptr, nullptr, 0, 10, true},
      {"pedestrian_ready_sigma_mps", &f.pedestrian_ready_sigma_mps, nullptr, nullptr, 0, 100, true},
      {"vehicle_ready_sigma_mps", &f.vehicle_ready_sigma_mps, nullptr, nullptr, 0, 100, true},
      {"reported_speed_sigma_mps", &f.reported_speed_sigma_mps, nullptr, nullptr, 0, 100, true},
      {"reported_heading_sigma_deg", &f.reported_heading_sigma_deg, nullptr, nullptr, 0, 180, true},
  };
}

// Shortest round-trip text of a number ("1.5", "20", "0.001").
std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

std::string Range(const Param& p) {
  const std::string lo = p.positive ? "(" : "[";
  return lo + Num(p.min) + ", " + (std::isinf(p.max) ? std::string("inf") : Num(p.max)) + "]";
}

// Empty when the parameter's value is in its range, else what is wrong with it.
std::string RangeProblem(const Param& p) {
  double v;
  if (p.number) {
    v = *p.number;
  } else if (p.integer) {
    v = *p.integer;
  } else {
    return "";
  }
  const bool ok = std::isfinite(v) && v >= p.min && v <= p.max && !(p.positive && v <= 0);
  return ok ? "" : Num(v) + " is outside " + Range(p);
}

void Check(const std::vector<Param>& params, const std::string& where) {
  for (const Param& p : params) {
    const std::string problem = RangeProblem(p);
    if (!problem.empty()) throw core::Error(where + "." + p.key + ": " + problem);
  }
}

std::string Line(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : "";
}

std::string KeyList(const std::vector<Param>& params, const char* extra) {
  std::string s;
  for (const Param& p : params) s += std::string(s.empty() ? "" : ", ") + p.key;
  if (extra) s += std::string(", ") + extra;
  return s;
}

void Apply(const YAML::Node& node, const std::string& path, const std::vector<Param>& params,
           const std::function<bool(const std::string&, const YAML::Node&)>& group,
           const char* group_name) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(path + Line(node) + ": expected a map of parameters");
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, path);
    const std::string key_path = path + "." + key;
    if (group && group(key, kv.second)) continue;
    const Param* param = nullptr;
    for (const Param& p : params) {
      if (key == p.key) param = &p;
    }
    if (!param) {
      throw core::Error(key_path + Line(kv.first) +
                        ": unknown key (allowed: " + KeyList(params, group_name) + ")");
    }
    const YAML::Node& v = kv.second;
    if (!v.IsScalar()) throw core::Error(key_path + Line(v) + ": expected a scalar");
    try {
      if (param->number) {
        *param->number = v.as<double>();
        if (!std::isfinite(*param->number)) throw YAML::Exception(v.Mark(), "not finite");
      } else if (param->integer) {
        *param->integer = v.as<int>();
      } else {
        *param->flag = v.as<bool>();
      }
    } catch (const YAML::Exception&) {
      const char* type = param->number    ? "a finite number"
                         : param->integer ? "an integer"
                                          : "true or false";
      throw core::Error(key_path + Line(v) + ": expected " + type + ", got '" + v.Scalar() + "'");
    }
    const std::string problem = RangeProblem(*param);
    if (!problem.empty()) throw core::Error(key_path + Line(v) + ": " + problem);
  }
}

}  // namespace

void ValidateEngineConfig(const EngineConfig& config, const std::string& where) {
  EngineConfig c = config;  // Params() takes addresses of a mutable struct
  Check(Params(c), where);
  Check(FilterParams(c.filter), where + ".filter");
  if (c.pet_clear_s < c.pet_serious_s) {
    throw core::Error(where + ".pet_clear_s: must be >= pet_serious_s (" + Num(c.pet_serious_s) +
                      ")");
  }
  if (c.sep_clear_m < c.sep_m) {
    throw core::Error(where + ".sep_clear_m: must be >= sep_m (" + Num(c.sep_m) + ")");
  }
  if (c.turn_decel_max_mps2 < c.turn_decel_mps2) {
    throw core::Error(where + ".turn_decel_max_mps2: must be >= turn_decel_mps2 (" +
                      Num(c.turn_decel_mps2) + ")");
  }
  if (c.step_s > c.horizon_s) throw core::Error(where + ".step_s: must be <= horizon_s");
  if (c.first_conflict_id == 0) throw core::Error(where + ": first conflict id must be >= 1");
}

EngineConfig LoadEngineConfig(const YAML::Node& node, const std::string& where) {
  EngineConfig c;
  Apply(
      node, where, Params(c),
      [&](const std::string& key, const YAML::Node& value) {
        if (key != "filter") return false;
        Apply(value, where + ".filter", FilterParams(c.filter), nullptr, nullptr);
        return true;
      },
      "filter");
  ValidateEngineConfig(c, where);
  return c;
}

double WarningTimeS(const EngineConfig& c, double speed_mps) {
  return c.t_react_s + speed_mps / (2 * c.decel_mps2) + c.t_latency_s;
}

double ImminentTimeS(const EngineConfig& c, double speed_mps) {
  return c.imminent_delay_s + speed_mps / (2 * c.imminent_decel_mps2);
}

}  // namespace p2cws::warn
