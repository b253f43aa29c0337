p2cws_add_test(test_nn SOURCES test_nn.cpp test_pointwise.cpp test_depthwise.cpp LIBS p2cws_nn opencv_imgcodecs opencv_imgproc)
# The library as ARM builds it (no kernel of ours: src/nn/CMakeLists.txt), on this machine.
if(TARGET p2cws_nn_portable)
  p2cws_add_test(test_nn_portable SOURCES test_portable.cpp LIBS p2cws_nn_portable opencv_imgcodecs opencv_imgproc)
endif()
