# One library per folder (docs/ARCHITECTURE.md, "Stages and folders"), in dependency order.
# Stages meet through core types; pipeline chains the stages, runner drives the pipeline from a
# source into sinks, service is the live unit around the runner, cli is the `p2cws` command.
add_library(p2cws_core
  core/types.cpp
  core/paths.cpp
  core/geometry2d.cpp
  core/geo.cpp
  core/warning.cpp
  core/lane_graph.cpp
  core/system.cpp
  core/yaml_file.cpp
)
target_link_libraries(p2cws_core PUBLIC opencv_core spdlog::spdlog yaml-cpp)
target_compile_definitions(p2cws_core PRIVATE
  P2CWS_DEFAULT_MODEL_DIR="${P2CWS_MODEL_DIR}"
  P2CWS_DEFAULT_DATA_DIR="${P2CWS_DATA_DIR}"
  P2CWS_DEFAULT_DEMO_VIDEO="${P2CWS_DEMO_VIDEO}")

add_subdirectory(io)
add_subdirectory(site)
add_subdirectory(nn)
add_subdirectory(detect)
add_subdirectory(track)
add_subdirectory(pose)
add_subdirectory(orientation)
add_subdirectory(features)
add_subdirectory(intent)
add_subdirectory(fuse)
add_subdirectory(warn)
add_subdirectory(analytics)
add_subdirectory(v2x)
add_subdirectory(pipeline)
add_subdirectory(eval)
add_subdirectory(runner)
add_subdirectory(service)
add_subdirectory(report)
add_subdirectory(collect)
add_subdirectory(cli)
