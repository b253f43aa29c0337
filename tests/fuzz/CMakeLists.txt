# libFuzzer targets (clang-14 with ASan + UBSan; the project itself builds with g++, so each
# fuzzer is compiled here by a direct clang++ command). CTest runs each for a bounded time over
# its committed corpus (new inputs go to the build folder, never into the source tree).
#   ctest -R fuzz_                    # the bounded CI run (P2CWS_FUZZ_SECONDS each)
#   build/tests/fuzz/fuzz_vehicle_report -max_total_time=600 build/tests/fuzz/corpus_vr \
#       tests/fuzz/corpus/vehicle_report            # a longer local run
find_program(P2CWS_CLANGXX NAMES clang++-14 clang++)
set(P2CWS_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzzer runs under CTest")
if(NOT P2CWS_CLANGXX)
  message(STATUS "fuzz: no clang++ found, fuzz targets not built")
  return()
endif()

set(fuzz_bin ${CMAKE_CURRENT_BINARY_DIR}/fuzz_vehicle_report)
set(fuzz_src
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_vehicle_report.cpp
  ${CMAKE_SOURCE_DIR}/src/io/vehicle_report.cpp
  ${CMAKE_SOURCE_DIR}/src/core/geo.cpp)
add_custom_command(OUTPUT ${fuzz_bin}
  COMMAND ${P2CWS_CLANGXX} -std=c++17 -g -O1 -fno-omit-frame-pointer
          -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
          -I${CMAKE_SOURCE_DIR}/src -I/usr/include/opencv4 ${fuzz_src} -o ${fuzz_bin}
  DEPENDS ${fuzz_src} ${CMAKE_SOURCE_DIR}/src/io/vehicle_report.h ${CMAKE_SOURCE_DIR}/src/core/geo.h
  COMMENT "clang++ libFuzzer target fuzz_vehicle_report"
  VERBATIM)
add_custom_target(fuzz_vehicle_report ALL DEPENDS ${fuzz_bin})

add_test(NAME fuzz_vehicle_report
  COMMAND ${CMAKE_COMMAND} -E env UBSAN_OPTIONS=halt_on_error=1
          sh -c "mkdir -p corpus_vr && exec \"$0\" -max_total_time=${P2CWS_FUZZ_SECONDS} -rss_limit_mb=1024 -max_len=8192 -print_final_stats=1 corpus_vr \"$1\""
          ${fuzz_bin} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/vehicle_report
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz_vehicle_report PROPERTIES TIMEOUT 120)
