p2cws_add_test(test_service SOURCES test_pipeline.cpp test_detect_ahead.cpp LIBS p2cws_service p2cws_io opencv_videoio yaml-cpp)
# End to end through the p2cws binary (env P2CWS_BIN): extract and run with a site.
p2cws_add_test(test_scene_run SOURCES test_extract.cpp test_scene_run.cpp test_warnings_run.cpp
  test_v2x_out.cpp
  LIBS p2cws_service p2cws_features p2cws_site nlohmann_json::nlohmann_json)
add_dependencies(test_scene_run p2cws)

# Live service pieces against real local servers (mosquitto); no models needed.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO_TEST REQUIRED IMPORTED_TARGET libmosquitto)
p2cws_add_test(test_mqtt SOURCES test_mqtt.cpp LIBS p2cws_live PkgConfig::MOSQUITTO_TEST)
p2cws_add_test(test_runtime SOURCES test_runtime.cpp test_fusion.cpp LIBS p2cws_live)
# `p2cws serve` as a process (needs the p2cws binary built) against mosquitto.
p2cws_add_test(test_serve SOURCES test_serve.cpp LIBS p2cws_core p2cws_site p2cws_v2x PkgConfig::MOSQUITTO_TEST
  nlohmann_json::nlohmann_json)
add_dependencies(test_serve p2cws)
