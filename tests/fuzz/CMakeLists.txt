# libFuzzer targets (clang-14 with ASan + UBSan; the project itself builds with g++, so each
# fuzzer is compiled here by a direct clang++ command). CTest runs each for a bounded time over
# its committed corpus (new inputs go to the build folder, never into the source tree).
#   ctest -R fuzz_                    # the bounded CI run (P2CWS_FUZZ_SECONDS each)
#   build/tests/fuzz/fuzz_vehicle_report -max_total_time=600 build/tests/fuzz/corpus_vr \
#       tests/fuzz/corpus/vehicle_report            # a longer local run
#   build/tests/fuzz/fuzz_site_json -max_total_time=600 -max_len=65536 \
#       build/tests/fuzz/corpus_site_json tests/fuzz/corpus/site_json
find_program(P2CWS_CLANGXX NAMES clang++-14 clang++)
set(P2CWS_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzzer runs under CTest")
if(NOT P2CWS_CLANGXX)
  message(STATUS "fuzz: no clang++ found, fuzz targets not built")
  return()
endif()

# p2cws_add_fuzzer(NAME CORPUS DIR MAX_LEN N SOURCES ... HEADERS ... LIBS ...): the target
# fuzz_NAME from SOURCES (tests/fuzz/fuzz_NAME.cpp first), and the CTest run fuzz_NAME over
# corpus/DIR.
function(p2cws_add_fuzzer name)
  cmake_parse_arguments(F "" "CORPUS;MAX_LEN" "SOURCES;HEADERS;LIBS" ${ARGN})
  set(bin ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name})
  add_custom_command(OUTPUT ${bin}
    COMMAND ${P2CWS_CLANGXX} -std=c++17 -g -O1 -fno-omit-frame-pointer
            -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
            -I${CMAKE_SOURCE_DIR}/src -I${CMAKE_CURRENT_SOURCE_DIR} -I/usr/include/opencv4
            ${F_SOURCES} ${F_LIBS} -o ${bin}
    DEPENDS ${F_SOURCES} ${F_HEADERS}
    COMMENT "clang++ libFuzzer target fuzz_${name}"
    VERBATIM)
  add_custom_target(fuzz_${name} ALL DEPENDS ${bin})
  add_test(NAME fuzz_${name}
    COMMAND ${CMAKE_COMMAND} -E env UBSAN_OPTIONS=halt_on_error=1
            sh -c "mkdir -p corpus_${F_CORPUS} && exec \"$0\" -max_total_time=${P2CWS_FUZZ_SECONDS} -rss_limit_mb=1024 -max_len=${F_MAX_LEN} -print_final_stats=1 corpus_${F_CORPUS} \"$1\""
            ${bin} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${F_CORPUS}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz_${name} PROPERTIES TIMEOUT 120)
endfunction()

# The OBU vehicle-report parser and validator (src/io/vehicle_report.h).
p2cws_add_fuzzer(vehicle_report CORPUS vehicle_report MAX_LEN 8192
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_vehicle_report.cpp
          ${CMAKE_SOURCE_DIR}/src/io/vehicle_report.cpp ${CMAKE_SOURCE_DIR}/src/core/geo.cpp
          ${CMAKE_SOURCE_DIR}/src/core/geometry2d.cpp ${CMAKE_SOURCE_DIR}/src/core/types.cpp
  HEADERS ${CMAKE_SOURCE_DIR}/src/io/vehicle_report.h ${CMAKE_SOURCE_DIR}/src/core/geo.h
          ${CMAKE_SOURCE_DIR}/src/core/types.h)

# The site editor's JSON -> YAML path (POST /api/site; src/service/site_json.h), with the site
# validation of what it emits. 64 KiB inputs: the bodies the gate reads whole.
p2cws_add_fuzzer(site_json CORPUS site_json MAX_LEN 65536
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_site_json.cpp
          ${CMAKE_SOURCE_DIR}/src/service/site_json.cpp ${CMAKE_SOURCE_DIR}/src/site/site.cpp
          ${CMAKE_SOURCE_DIR}/src/core/geometry2d.cpp ${CMAKE_SOURCE_DIR}/src/core/geo.cpp
          ${CMAKE_SOURCE_DIR}/src/core/yaml_file.cpp ${CMAKE_SOURCE_DIR}/src/core/lane_graph.cpp
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/site_json_entry.h
          ${CMAKE_SOURCE_DIR}/src/service/site_json.h ${CMAKE_SOURCE_DIR}/src/site/site.h
  LIBS -lyaml-cpp -lopencv_core -lopencv_imgproc -lopencv_calib3d)
