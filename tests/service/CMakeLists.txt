p2cws_add_test(test_service SOURCES test_pipeline.cpp LIBS p2cws_service p2cws_io opencv_videoio yaml-cpp)
