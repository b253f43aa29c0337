# Collision-warning engine (docs/WARNINGS.md): motion filters, prediction, conflict decision and
# levels (no I/O), the YAML loaders of its config and of scenario files, and the scenario bench.
# Depends on core only.
add_library(p2cws_warn
  config.cpp
  kinematics.cpp
  routes.cpp
  signals.cpp
  conflict.cpp
  engine.cpp
  event_json.cpp
  scenario.cpp
  scenario_bench.cpp
)
target_link_libraries(p2cws_warn PUBLIC p2cws_core opencv_core yaml-cpp nlohmann_json::nlohmann_json)
