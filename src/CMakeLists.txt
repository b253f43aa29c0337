# One library per stage (docs/ARCHITECTURE.md); only cli (and later service) links them together.
add_library(p2cws_core
  core/types.cpp
  core/paths.cpp
  core/geometry2d.cpp
  core/geo.cpp
  core/feature_values.cpp
  core/warning.cpp
)
target_link_libraries(p2cws_core PUBLIC opencv_core spdlog::spdlog)
target_compile_definitions(p2cws_core PRIVATE
  P2CWS_DEFAULT_MODEL_DIR="${P2CWS_MODEL_DIR}"
  P2CWS_DEFAULT_DATA_DIR="${P2CWS_DATA_DIR}"
  P2CWS_DEFAULT_DEMO_VIDEO="${P2CWS_DEMO_VIDEO}")

foreach(stage io site nn detect track pose analysis features intent warn v2x service)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()

add_subdirectory(cli)
