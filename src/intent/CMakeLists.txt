# Intention stage (Section V): windowing protocol, models, training, evaluation, study,
# runtime inference and the work behind `p2cws intent` (commands.h). LibTorch is confined to intent_model.cpp and trainer.cpp; every header
# is torch-free, so the CLI and the tests compile fast.
if(NOT P2CWS_WITH_TORCH)
  message(STATUS "p2cws_intent: skipped (P2CWS_WITH_TORCH=OFF)")
  return()
endif()

# Debian's libtorch-dev puts its package config in /usr/lib/<multiarch triplet>/cmake/Torch
# (x86_64-linux-gnu, aarch64-linux-gnu, ...), which find_package searches by itself through
# CMAKE_LIBRARY_ARCHITECTURE; the hint only makes that explicit. Another LibTorch: -DTorch_DIR=.
find_package(Torch REQUIRED HINTS "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/Torch")

add_library(p2cws_intent
  windowing.cpp
  dataset.cpp
  metrics.cpp
  crossval.cpp
  presets.cpp
  study.cpp
  plot.cpp
  runtime.cpp
  live.cpp
  intent_model.cpp
  trainer.cpp
  commands.cpp
)
target_link_libraries(p2cws_intent
  PUBLIC p2cws_core p2cws_features nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE ${TORCH_LIBRARIES} spdlog::spdlog)
target_compile_definitions(p2cws_intent PUBLIC P2CWS_HAVE_TORCH=1)
