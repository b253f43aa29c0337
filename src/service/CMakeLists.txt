# The live unit (docs/SERVICE.md, docs/MQTT.md): `p2cws serve` = the runner in live mode plus
# MQTT, the dashboard and site editor, CAM input, systemd readiness and watchdog.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(p2cws_service messages.cpp mqtt.cpp dashboard.cpp dashboard_pages.cpp dashboard_history.cpp site_edit.cpp
  site_json.cpp atomic_file.cpp http_front.cpp http_policy.cpp
  fusion.cpp live_sink.cpp cam_input.cpp signal_input.cpp metrics.cpp instance_lock.cpp serve_config.cpp serve.cpp)
target_link_libraries(p2cws_service
  PUBLIC p2cws_core p2cws_io p2cws_site p2cws_runner nlohmann_json::nlohmann_json
  PRIVATE p2cws_report PkgConfig::MOSQUITTO PkgConfig::HTTPLIB PkgConfig::SYSTEMD spdlog::spdlog
          Threads::Threads yaml-cpp opencv_imgcodecs p2cws_v2x p2cws_v2x_security)
