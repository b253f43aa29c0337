# Benchmarks: one program per stage (Google Benchmark); they print figures, never assert.
add_executable(bench_models bench_models.cpp)
target_link_libraries(bench_models PRIVATE p2cws_detect p2cws_pose opencv_videoio benchmark::benchmark)
add_executable(bench_track bench_track.cpp)
target_link_libraries(bench_track PRIVATE p2cws_track benchmark::benchmark)
if(TARGET p2cws_intent)
  add_executable(bench_intent bench_intent.cpp)
  target_link_libraries(bench_intent PRIVATE p2cws_intent benchmark::benchmark)
endif()
add_executable(bench_orientation bench_orientation.cpp)
target_link_libraries(bench_orientation PRIVATE p2cws_analysis p2cws_pose benchmark::benchmark)
target_compile_definitions(bench_orientation PRIVATE P2CWS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Ours vs the peers (tools/bench_peers.sh drives it; docs/PERFORMANCE.md).
add_executable(bench_nn bench_nn.cpp)
target_link_libraries(bench_nn PRIVATE p2cws_nn opencv_imgcodecs opencv_imgproc opencv_videoio
                      nlohmann_json::nlohmann_json)
target_compile_definitions(bench_nn PRIVATE P2CWS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_executable(bench_detector_sizes bench_detector_sizes.cpp)
target_link_libraries(bench_detector_sizes PRIVATE p2cws_detect opencv_imgcodecs opencv_videoio)
