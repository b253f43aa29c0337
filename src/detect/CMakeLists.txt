add_library(p2cws_detect detector.cpp)
target_link_libraries(p2cws_detect PUBLIC p2cws_core p2cws_nn opencv_dnn opencv_imgproc PRIVATE yaml-cpp)
