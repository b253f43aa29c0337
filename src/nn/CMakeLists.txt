# Inference backends (docs/PERFORMANCE.md, docs/MODELS.md): XNNPACK from Debian 12's
# libxnnpack-dev + libpthreadpool-dev, and OpenCV DNN as the reference.
find_library(P2CWS_XNNPACK_LIB XNNPACK)
find_library(P2CWS_PTHREADPOOL_LIB pthreadpool)
find_path(P2CWS_XNNPACK_INCLUDE xnnpack.h)
if(NOT P2CWS_XNNPACK_LIB OR NOT P2CWS_PTHREADPOOL_LIB OR NOT P2CWS_XNNPACK_INCLUDE)
  message(FATAL_ERROR "XNNPACK not found: apt-get install libxnnpack-dev libpthreadpool-dev "
                      "(scripts/setup.sh installs them)")
endif()
add_library(p2cws_nn onnx_graph.cpp nhwc_graph.cpp isa.cpp pointwise.cpp depthwise.cpp model.cpp
                     configured.cpp)
# Our own kernels, per ISA (nn/isa.h), as ncnn gates its per-ISA sources: each file is built
# with its ISA's flags and only on a processor that has that ISA family; the rest of the
# library is built for the baseline. On ARM every convolution runs on XNNPACK's NEON kernels.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(p2cws_nn PRIVATE pointwise_avx512.cpp depthwise_avx512.cpp pointwise_avx2.cpp
                                   depthwise_avx2.cpp)
  set_source_files_properties(pointwise_avx512.cpp depthwise_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f")
  set_source_files_properties(pointwise_avx2.cpp depthwise_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-mfma")
  target_compile_definitions(p2cws_nn PRIVATE P2CWS_NN_X86=1)
endif()
target_include_directories(p2cws_nn PRIVATE ${P2CWS_XNNPACK_INCLUDE})
target_link_libraries(p2cws_nn PUBLIC p2cws_core opencv_core PRIVATE opencv_dnn yaml-cpp
                      ${P2CWS_XNNPACK_LIB} ${P2CWS_PTHREADPOOL_LIB} Threads::Threads)
# The manifest names each model's default backend; P2CWS_MANIFEST overrides it at run time.
target_compile_definitions(p2cws_nn PRIVATE
  P2CWS_DEFAULT_MANIFEST="${P2CWS_MANIFEST_FILE}")
