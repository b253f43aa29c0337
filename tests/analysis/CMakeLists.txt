# Orientation (src/analysis): maths and loaders on hand-made data, the real model on the labelled
# vtest.avi fixture (tests/fixtures/orientation), and the `p2cws orientation` / `eval orientation`
# commands (env P2CWS_BIN; the p2cws target is built first).
p2cws_add_test(test_analysis
  SOURCES test_orientation_math.cpp test_orientation_data.cpp test_orientation_vtest.cpp
          test_orientation_cli.cpp
  LIBS p2cws_analysis p2cws_pose opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(test_analysis p2cws)
# Scene features (pcnc and metric modes) on hand-computed values: no models, fast.
p2cws_add_test(test_scene SOURCES test_pcnc_features.cpp test_metric_features.cpp
  LIBS p2cws_analysis p2cws_site)
