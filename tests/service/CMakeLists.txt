# The live unit against real local servers (mosquitto): the MQTT link, the vehicle pairing of the
# object list, and `p2cws serve` as a process (needs the p2cws binary built).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO_TEST REQUIRED IMPORTED_TARGET libmosquitto)
p2cws_add_test(test_mqtt SOURCES test_mqtt.cpp LIBS p2cws_service PkgConfig::MOSQUITTO_TEST)
p2cws_add_test(test_fusion SOURCES test_fusion.cpp test_instance_lock.cpp test_security_metrics.cpp
  test_cam_indicator.cpp
  LIBS p2cws_service p2cws_v2x_security p2cws_v2x p2cws_warn)
target_include_directories(test_fusion PRIVATE ${CMAKE_SOURCE_DIR}/tests/v2x)
p2cws_add_test(test_serve SOURCES test_serve.cpp LIBS p2cws_core p2cws_site p2cws_v2x p2cws_v2x_security
  PkgConfig::MOSQUITTO_TEST nlohmann_json::nlohmann_json)
add_dependencies(test_serve p2cws)
# Start-up with the camera away: status, stop on --run-for and SIGTERM (the p2cws binary).
p2cws_add_test(test_serve_boot SOURCES test_serve_boot.cpp LIBS PkgConfig::MOSQUITTO_TEST
  nlohmann_json::nlohmann_json)
add_dependencies(test_serve_boot p2cws)
# The site editor's save path (service/site_edit.h, atomic_file.h).
p2cws_add_test(test_site_edit SOURCES test_site_edit.cpp LIBS p2cws_service p2cws_site yaml-cpp)
# The committed fuzz corpus of the editor's JSON -> YAML path, replayed in the normal build.
p2cws_add_test(test_site_json_corpus SOURCES test_site_json_corpus.cpp LIBS p2cws_service
  p2cws_site yaml-cpp)
target_include_directories(test_site_json_corpus PRIVATE ${CMAKE_SOURCE_DIR}/tests/fuzz)
# The dashboard's HTTP boundary, in-process (service/dashboard.h, http_front.h, http_policy.h)
# and against `p2cws serve`.
p2cws_add_test(test_http SOURCES test_http.cpp LIBS p2cws_service p2cws_site)
p2cws_add_test(test_serve_http SOURCES test_serve_http.cpp LIBS p2cws_core p2cws_v2x
  nlohmann_json::nlohmann_json)
add_dependencies(test_serve_http p2cws)
# The conflict record of `p2cws serve` (docs/ANALYTICS.md): MQTT <prefix>/conflicts against the
# store, conflict ids continuing across restarts (the p2cws binary, the demo's models).
p2cws_add_test(test_serve_record SOURCES test_serve_record.cpp LIBS p2cws_core PkgConfig::MOSQUITTO_TEST
  SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(test_serve_record p2cws)
# SPATEM -> the warning engine in `p2cws serve`, signed (docs/V2X.md "MAPEM / SPATEM in").
p2cws_add_test(test_serve_signals SOURCES test_serve_signals.cpp LIBS p2cws_core p2cws_site
  p2cws_v2x p2cws_v2x_security PkgConfig::MOSQUITTO_TEST nlohmann_json::nlohmann_json)
add_dependencies(test_serve_signals p2cws)
# The dashboard's conflict history in-process (/api/conflicts, /clips/, /report) on databases
# with the documented schema (tests/report/report_test_db.h).
p2cws_add_test(test_history SOURCES test_history.cpp LIBS p2cws_service SQLite::SQLite3)
# MAPEM / SPATEM in over UDP loopback (service/signal_input.h).
p2cws_add_test(test_signal_input SOURCES test_signal_input.cpp LIBS p2cws_service p2cws_v2x
  p2cws_v2x_security)
