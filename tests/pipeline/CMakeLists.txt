# The per-frame pipeline and its detect-ahead thread on real models; end to end through the
# p2cws binary (env P2CWS_BIN): a run with a site (scene, intention, warnings).
p2cws_add_test(test_pipeline SOURCES test_pipeline.cpp test_detect_ahead.cpp
  LIBS p2cws_pipeline p2cws_io opencv_videoio yaml-cpp)
p2cws_add_test(test_scene_run SOURCES test_scene_run.cpp test_warnings_run.cpp
  LIBS p2cws_pipeline p2cws_features p2cws_site nlohmann_json::nlohmann_json)
add_dependencies(test_scene_run p2cws)
