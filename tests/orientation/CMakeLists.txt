# Orientation (src/orientation): eqs. 3-4 and the angle convention on hand-made poses, and the
# real pose model on the labelled vtest.avi fixture (tests/fixtures/orientation).
p2cws_add_test(test_orientation
  SOURCES test_orientation_math.cpp test_orientation_vtest.cpp
  LIBS p2cws_orientation p2cws_eval p2cws_pose opencv_imgcodecs nlohmann_json::nlohmann_json)
