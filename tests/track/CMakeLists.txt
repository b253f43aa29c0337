p2cws_add_test(test_track
  SOURCES test_linear_assignment.cpp test_mot_format.cpp test_mot_seqinfo.cpp test_mot_metrics.cpp
          test_kalman.cpp test_tracker.cpp test_tracker_config.cpp test_static_filter.cpp
          test_tracker_start.cpp
  LIBS p2cws_track)

# Runs the p2cws binary (env P2CWS_BIN); build it first.
p2cws_add_test(test_track_cli
  SOURCES test_track_cli.cpp
  LIBS p2cws_core nlohmann_json::nlohmann_json)
add_dependencies(test_track_cli p2cws)
