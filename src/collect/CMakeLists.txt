# The city's conflict collector (`p2cws collect`, docs/ANALYTICS.md "City database"): conflict
# records from the city MQTT broker, checked at the boundary, stored once per (rsu_id,
# conflict_id) in PostgreSQL (libpq). Depends on core and analytics (the record's value type).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(p2cws_collect
  record_check.cpp
  pg_store.cpp
  collector.cpp
)
target_link_libraries(p2cws_collect
  PUBLIC p2cws_core p2cws_analytics nlohmann_json::nlohmann_json
  PRIVATE PostgreSQL::PostgreSQL PkgConfig::MOSQUITTO spdlog::spdlog Threads::Threads)
