p2cws_add_test(test_service SOURCES test_pipeline.cpp LIBS p2cws_service p2cws_io opencv_videoio yaml-cpp)
# End to end through the p2cws binary (env P2CWS_BIN): extract and run with a site.
p2cws_add_test(test_scene_run SOURCES test_extract.cpp test_scene_run.cpp test_warnings_run.cpp
  test_v2x_out.cpp
  LIBS p2cws_service p2cws_features p2cws_site nlohmann_json::nlohmann_json)
add_dependencies(test_scene_run p2cws)
