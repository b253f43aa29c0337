# Runs the p2cws binary (env P2CWS_BIN); build it first.
p2cws_add_test(test_cli SOURCES test_cli.cpp LIBS p2cws_core nlohmann_json::nlohmann_json opencv_videoio)
add_dependencies(test_cli p2cws)
