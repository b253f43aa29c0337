p2cws_add_test(test_detect SOURCES test_decode.cpp test_real.cpp LIBS p2cws_detect opencv_videoio opencv_imgcodecs yaml-cpp)
