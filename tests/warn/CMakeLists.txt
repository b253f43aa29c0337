# Warning engine (src/warn): prediction, conflict geometry, levels, the engine's state machine,
# the config and scenario loaders, the scenario bench over tests/scenarios and the
# `p2cws scenarios` command (env P2CWS_BIN; the p2cws target is built first).
p2cws_add_test(test_warn
  SOURCES test_kinematics.cpp test_conflict.cpp test_engine.cpp test_config.cpp
          test_scenario.cpp test_scenario_bench.cpp test_scenarios_cli.cpp
          test_lanes.cpp test_engine_tentative.cpp
  LIBS p2cws_warn yaml-cpp nlohmann_json::nlohmann_json)
add_dependencies(test_warn p2cws)
