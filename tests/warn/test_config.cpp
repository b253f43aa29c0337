// EngineConfig defaults (the issue's values) and its YAML loader's errors.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "warn/config.h"

namespace p2cws::warn {
namespace {

std::string LoadError(const std::string& yaml) {
  try {
    LoadEngineConfig(YAML::Load(yaml), "sites/x.yaml: warnings");
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(EngineConfig, DefaultsAreTheIssuesValues) {
  const EngineConfig c;
  EXPECT_EQ(c.p_enter, 0.5);
  EXPECT_EQ(c.start_speed_mps, 1.4);
  EXPECT_EQ(c.standing_speed_mps, 0.3);
  EXPECT_EQ(c.pedestrian_radius_m, 0.3);
  EXPECT_EQ(c.vehicle_length_m, 4.5);
  EXPECT_EQ(c.vehicle_width_m, 1.8);
  EXPECT_EQ(c.horizon_s, 8.0);
  EXPECT_EQ(c.sep_m, 0.5);
  EXPECT_EQ(c.stop_margin_m, 1.0);
  EXPECT_EQ(c.pet_serious_s, 1.0);
  EXPECT_EQ(c.pet_clear_s, 2.0);
  EXPECT_EQ(c.t_react_s, 1.5);
  EXPECT_EQ(c.decel_mps2, 3.4);
  EXPECT_EQ(c.t_latency_s, 0.3);
  EXPECT_EQ(c.imminent_delay_s, 1.2);
  EXPECT_EQ(c.imminent_decel_mps2, 4.0);
  EXPECT_EQ(c.advisory_s, 6.0);
  EXPECT_EQ(c.reissue_hz, 10.0);
  EXPECT_NO_THROW(ValidateEngineConfig(c, "defaults"));
  // A null node (an empty `warnings:` section) gives the defaults.
  EXPECT_EQ(LoadEngineConfig(YAML::Node(), "x").horizon_s, 8.0);
}

TEST(EngineConfig, LoadsOverrides) {
  const EngineConfig c =
      LoadEngineConfig(YAML::Load("{horizon_s: 6, onset_ticks: 3, pedestrian_on_road: false,"
                                  " filter: {vehicle_jerk_psd: 2.5}}"),
                       "w");
  EXPECT_EQ(c.horizon_s, 6.0);
  EXPECT_EQ(c.onset_ticks, 3);
  EXPECT_FALSE(c.pedestrian_on_road);
  EXPECT_EQ(c.filter.vehicle_jerk_psd, 2.5);
  EXPECT_EQ(c.sep_m, 0.5);  // untouched
}

TEST(EngineConfig, ErrorsNameFileKeyAndLine) {
  std::string e = LoadError("horizon_s: 8\nsep: 0.5\n");
  EXPECT_NE(e.find("sites/x.yaml: warnings.sep (line 2): unknown key (allowed: horizon_s,"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("filter"), std::string::npos) << e;  // the list names the group too
  e = LoadError("filter:\n  vehicle_jerk: 1\n");
  EXPECT_NE(e.find("warnings.filter.vehicle_jerk (line 2): unknown key"), std::string::npos) << e;
  e = LoadError("t_react_s: fast\n");
  EXPECT_NE(e.find("warnings.t_react_s (line 1): expected a finite number, got 'fast'"),
            std::string::npos)
      << e;
  e = LoadError("t_react_s: .nan\n");
  EXPECT_NE(e.find("warnings.t_react_s (line 1): expected a finite number"), std::string::npos)
      << e;
  e = LoadError("onset_ticks: 1.5\n");
  EXPECT_NE(e.find("expected an integer"), std::string::npos) << e;
  e = LoadError("p_enter: 1.5\n");
  EXPECT_NE(e.find("warnings.p_enter (line 1): 1.5"), std::string::npos) << e;
  EXPECT_NE(e.find("outside [0, 1]"), std::string::npos) << e;
  e = LoadError("decel_mps2: 0\n");
  EXPECT_NE(e.find("outside (0, 20]"), std::string::npos) << e;
  e = LoadError("pet_serious_s: 3\n");  // above pet_clear_s 2.0
  EXPECT_NE(e.find("pet_clear_s: must be >= pet_serious_s"), std::string::npos) << e;
  e = LoadError("[1, 2]");
  EXPECT_NE(e.find("expected a map"), std::string::npos) << e;
}

}  // namespace
}  // namespace p2cws::warn
