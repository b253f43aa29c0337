# The city collector (src/collect) and the report's PostgreSQL loader: the record check by hand,
# and end to end against real servers started by the tests: a PostgreSQL cluster (initdb in a
# temp folder, as `nobody` when root) and two mosquitto brokers, an RSU one bridged to a city one
# (pg_test_cluster.h, ../common/mqtt_test_util.h). `p2cws collect` as a process (env P2CWS_BIN).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
p2cws_add_test(test_collect
  SOURCES test_record_check.cpp test_collect.cpp
  LIBS p2cws_collect p2cws_report p2cws_analytics PostgreSQL::PostgreSQL PkgConfig::MOSQUITTO
       SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(test_collect p2cws)
