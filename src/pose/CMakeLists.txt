add_library(p2cws_pose pose_estimator.cpp)
target_link_libraries(p2cws_pose PUBLIC p2cws_core p2cws_nn opencv_dnn opencv_imgproc PRIVATE yaml-cpp)
