add_library(p2cws_service pipeline.cpp detect_ahead.cpp run.cpp extract.cpp orientation_track_eval.cpp v2x_out.cpp)
target_link_libraries(p2cws_service PUBLIC p2cws_core p2cws_detect p2cws_pose p2cws_site
  p2cws_analysis p2cws_features p2cws_io p2cws_warn p2cws_v2x Threads::Threads PRIVATE yaml-cpp
  spdlog::spdlog)
if(TARGET p2cws_track)
  target_link_libraries(p2cws_service PUBLIC p2cws_track)
  target_compile_definitions(p2cws_service PUBLIC P2CWS_HAVE_TRACK)
endif()
if(TARGET p2cws_intent)
  target_link_libraries(p2cws_service PUBLIC p2cws_intent)
  target_compile_definitions(p2cws_service PUBLIC P2CWS_HAVE_INTENT)
endif()

# The live service around the pipeline (docs/SERVICE.md, docs/MQTT.md). p2cws_live (messages,
# MQTT link, runtime, dashboard, site editing) needs no models, so its tests run without them;
# `serve.cpp` puts everything together and lives in p2cws_service.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(p2cws_live messages.cpp mqtt.cpp runtime.cpp dashboard.cpp dashboard_pages.cpp
  site_edit.cpp fusion.cpp)
target_link_libraries(p2cws_live PUBLIC p2cws_core p2cws_io p2cws_site nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MOSQUITTO PkgConfig::HTTPLIB spdlog::spdlog Threads::Threads yaml-cpp
  opencv_imgcodecs)
target_sources(p2cws_service PRIVATE serve.cpp)
target_link_libraries(p2cws_service PUBLIC p2cws_live p2cws_io p2cws_site PRIVATE PkgConfig::SYSTEMD)
