add_library(p2cws_service pipeline.cpp)
target_link_libraries(p2cws_service PUBLIC p2cws_core p2cws_detect p2cws_pose PRIVATE yaml-cpp)
if(TARGET p2cws_track)
  target_link_libraries(p2cws_service PUBLIC p2cws_track)
  target_compile_definitions(p2cws_service PUBLIC P2CWS_HAVE_TRACK)
endif()

# The live service around the pipeline (docs/SERVICE.md, docs/MQTT.md): messages, MQTT link,
# runtime, dashboard. A separate library so that tests of the link need no models.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(p2cws_live messages.cpp mqtt.cpp runtime.cpp)
target_link_libraries(p2cws_live PUBLIC p2cws_core p2cws_io nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MOSQUITTO spdlog::spdlog Threads::Threads)
target_link_libraries(p2cws_service PUBLIC p2cws_live)
