# Tests: one executable per stage folder under tests/, all discovered by CTest.
# p2cws_add_test(NAME SOURCES... LIBS ...)
function(p2cws_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_compile_definitions(${name} PRIVATE
    P2CWS_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    P2CWS_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "P2CWS_BIN=${CMAKE_BINARY_DIR}/p2cws")
endfunction()

# The cache folder as scripts/setup.sh finds it (P2CWS_CACHE, else $XDG_CACHE_HOME/p2cws, else
# $HOME/.cache/p2cws): where the tests look for what setup.sh installed (tools/, dashboard/).
if(DEFINED ENV{P2CWS_CACHE} AND NOT "$ENV{P2CWS_CACHE}" STREQUAL "")
  set(P2CWS_TEST_CACHE_DIR "$ENV{P2CWS_CACHE}")
elseif(DEFINED ENV{XDG_CACHE_HOME} AND NOT "$ENV{XDG_CACHE_HOME}" STREQUAL "")
  set(P2CWS_TEST_CACHE_DIR "$ENV{XDG_CACHE_HOME}/p2cws")
else()
  set(P2CWS_TEST_CACHE_DIR "$ENV{HOME}/.cache/p2cws")
endif()

# P2CWS_ONLY_TESTS (developer option): a ;-list of test folders to build, e.g. "core;detect".
set(P2CWS_ONLY_TESTS "" CACHE STRING "Build only these tests/ folders (empty: all)")
file(GLOB P2CWS_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${P2CWS_TEST_DIRS})
  get_filename_component(dir_name ${dir} NAME)
  if(P2CWS_ONLY_TESTS AND NOT dir_name IN_LIST P2CWS_ONLY_TESTS)
    continue()
  endif()
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
