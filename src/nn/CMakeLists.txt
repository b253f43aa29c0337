# Inference backends (docs/PERFORMANCE.md, docs/MODELS.md): XNNPACK from Debian 12's
# libxnnpack-dev + libpthreadpool-dev, and OpenCV DNN as the reference.
find_library(P2CWS_XNNPACK_LIB XNNPACK)
find_library(P2CWS_PTHREADPOOL_LIB pthreadpool)
find_path(P2CWS_XNNPACK_INCLUDE xnnpack.h)
if(NOT P2CWS_XNNPACK_LIB OR NOT P2CWS_PTHREADPOOL_LIB OR NOT P2CWS_XNNPACK_INCLUDE)
  message(FATAL_ERROR "XNNPACK not found: apt-get install libxnnpack-dev libpthreadpool-dev "
                      "(scripts/setup.sh installs them)")
endif()

# Our own kernels, per ISA (nn/isa.h), gated as ncnn gates its per-ISA sources: each file is
# built with its ISA's flags, and only when the target processor has that ISA family; the rest
# of the library is built for the baseline. On ARM every convolution runs on XNNPACK's NEON
# kernels. P2CWS_NN_X86_KERNELS=OFF builds x86-64 as ARM is built (no kernel of ours).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(P2CWS_NN_X86_DEFAULT ON)
else()
  set(P2CWS_NN_X86_DEFAULT OFF)
endif()
option(P2CWS_NN_X86_KERNELS "Build the AVX-512F and AVX2 kernel files (x86-64 only)"
       ${P2CWS_NN_X86_DEFAULT})
set(P2CWS_NN_SOURCES onnx_graph.cpp nhwc_graph.cpp isa.cpp pointwise.cpp depthwise.cpp model.cpp
                     configured.cpp)
set(P2CWS_NN_X86_SOURCES pointwise_avx512.cpp depthwise_avx512.cpp pointwise_avx2.cpp
                         depthwise_avx2.cpp)
set_source_files_properties(pointwise_avx512.cpp depthwise_avx512.cpp PROPERTIES
                            COMPILE_OPTIONS "-mavx512f")
set_source_files_properties(pointwise_avx2.cpp depthwise_avx2.cpp PROPERTIES
                            COMPILE_OPTIONS "-mavx2;-mfma")

# p2cws_nn_library(NAME X86): the library, with the x86 kernel files or without them.
function(p2cws_nn_library name x86)
  add_library(${name} ${P2CWS_NN_SOURCES})
  if(x86)
    target_sources(${name} PRIVATE ${P2CWS_NN_X86_SOURCES})
    target_compile_definitions(${name} PRIVATE P2CWS_NN_X86=1)
  endif()
  target_include_directories(${name} PRIVATE ${P2CWS_XNNPACK_INCLUDE})
  target_link_libraries(${name} PUBLIC p2cws_core opencv_core PRIVATE opencv_dnn yaml-cpp
                        ${P2CWS_XNNPACK_LIB} ${P2CWS_PTHREADPOOL_LIB} Threads::Threads)
  # The manifest names each model's default backend; P2CWS_MANIFEST overrides it at run time.
  target_compile_definitions(${name} PRIVATE P2CWS_DEFAULT_MANIFEST="${P2CWS_MANIFEST_FILE}")
endfunction()

p2cws_nn_library(p2cws_nn ${P2CWS_NN_X86_KERNELS})
# The build of a processor without our kernels (ARM), on this machine: tests/nn's
# test_nn_portable runs it, so that path is tested where the kernels exist too.
if(P2CWS_BUILD_TESTS AND P2CWS_NN_X86_KERNELS)
  p2cws_nn_library(p2cws_nn_portable OFF)
endif()
