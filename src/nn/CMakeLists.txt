# Inference backends (docs/PERFORMANCE.md, docs/MODELS.md): XNNPACK from Debian 12's
# libxnnpack-dev + libpthreadpool-dev, and OpenCV DNN as the reference.
find_library(P2CWS_XNNPACK_LIB XNNPACK)
find_library(P2CWS_PTHREADPOOL_LIB pthreadpool)
find_path(P2CWS_XNNPACK_INCLUDE xnnpack.h)
if(NOT P2CWS_XNNPACK_LIB OR NOT P2CWS_PTHREADPOOL_LIB OR NOT P2CWS_XNNPACK_INCLUDE)
  message(FATAL_ERROR "XNNPACK not found: apt-get install libxnnpack-dev libpthreadpool-dev "
                      "(scripts/setup.sh installs them)")
endif()
add_library(p2cws_nn onnx_graph.cpp nhwc_graph.cpp pointwise.cpp depthwise.cpp model.cpp configured.cpp)
target_include_directories(p2cws_nn PRIVATE ${P2CWS_XNNPACK_INCLUDE})
target_link_libraries(p2cws_nn PUBLIC p2cws_core opencv_core PRIVATE opencv_dnn yaml-cpp
                      ${P2CWS_XNNPACK_LIB} ${P2CWS_PTHREADPOOL_LIB} Threads::Threads)
# The manifest names each model's default backend; P2CWS_MANIFEST overrides it at run time.
target_compile_definitions(p2cws_nn PRIVATE
  P2CWS_DEFAULT_MANIFEST="${CMAKE_SOURCE_DIR}/models/manifest")
