# The runner: its threads (Runtime, with a scripted process function), and through the p2cws
# binary `extract`, the V2X output and the golden replay (byte-identical outputs of `p2cws run`).
p2cws_add_test(test_runtime SOURCES test_runtime.cpp test_runner_time.cpp LIBS p2cws_runner
  opencv_imgcodecs)
p2cws_add_test(test_runner SOURCES test_extract.cpp test_v2x_out.cpp test_golden_replay.cpp
  LIBS p2cws_runner p2cws_features p2cws_site nlohmann_json::nlohmann_json SQLite::SQLite3)
add_dependencies(test_runner p2cws)
# Conflict clips through the conflict sink (synthetic frames) and `p2cws run` on the demo.
p2cws_add_test(test_clips SOURCES test_clips.cpp
  LIBS p2cws_runner nlohmann_json::nlohmann_json SQLite::SQLite3 opencv_videoio)
add_dependencies(test_clips p2cws)
# `p2cws site check` of the two-camera vtest site (crops of the demo video's first frame).
p2cws_add_test(test_site_check SOURCES test_site_check.cpp
  LIBS p2cws_runner nlohmann_json::nlohmann_json opencv_videoio opencv_imgcodecs)
