# Orientation datasets and scores (src/eval) on hand-made data, and the `p2cws orientation` /
# `eval orientation` commands (env P2CWS_BIN; the p2cws target is built first).
p2cws_add_test(test_eval SOURCES test_orientation_data.cpp test_orientation_cli.cpp
  LIBS p2cws_eval opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(test_eval p2cws)
