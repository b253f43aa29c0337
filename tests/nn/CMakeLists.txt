p2cws_add_test(test_nn SOURCES test_nn.cpp test_pointwise.cpp test_depthwise.cpp LIBS p2cws_nn opencv_imgcodecs opencv_imgproc)
