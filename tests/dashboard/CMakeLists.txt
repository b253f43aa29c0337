# The dashboard in headless Debian Chromium (tests/dashboard/ui_test.mjs, playwright-core from
# the npm cache that scripts/setup.sh fills). Needs the p2cws binary.
set(P2CWS_UI_NODE_MODULES "${P2CWS_TEST_CACHE_DIR}/npm/ui-test/node_modules" CACHE PATH
    "node_modules holding playwright-core for the dashboard test")
find_program(P2CWS_NODE node)
if(NOT P2CWS_NODE)
  message(STATUS "dashboard test: node not found, not added")
  return()
endif()
add_test(NAME dashboard_ui
  COMMAND ${CMAKE_COMMAND} -E env P2CWS_BIN=${CMAKE_BINARY_DIR}/p2cws
          NODE_PATH=${P2CWS_UI_NODE_MODULES} P2CWS_DEMO_VIDEO_PATH=${P2CWS_DEMO_VIDEO}
          ${P2CWS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/ui_test.mjs)
# Exit 77: skipped by the one policy (tests/common/test_paths.h): the demo video is missing and
# P2CWS_REQUIRE_DATA is not set (e.g. the sanitizer build, which points it at an absent path).
set_tests_properties(dashboard_ui PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)

# The bird's-eye map in headless Chromium (tests/dashboard/map_test.mjs): `p2cws serve` on the
# demo live with its site, pipeline and OBU car; /api/map and the drawn map against the state.
add_test(NAME dashboard_map
  COMMAND ${CMAKE_COMMAND} -E env P2CWS_BIN=${CMAKE_BINARY_DIR}/p2cws
          P2CWS_SOURCE_DIR=${CMAKE_SOURCE_DIR} P2CWS_MODEL_PATH=${P2CWS_MODEL_DIR}/centernet.onnx
          NODE_PATH=${P2CWS_UI_NODE_MODULES} P2CWS_DEMO_VIDEO_PATH=${P2CWS_DEMO_VIDEO}
          ${P2CWS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/map_test.mjs)
set_tests_properties(dashboard_map PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)

# The conflict history in headless Chromium (tests/dashboard/history_test.mjs): `p2cws serve`
# records the demo's conflicts with their clips (H.264 `avc1` in MP4: the pair Debian's Chromium
# plays, docs/ANALYTICS.md "Dashboard history"), and a second `serve` shows them on /history
# (a clip plays) and /report. write_test_clip writes the clips of codec_probe.mjs.
add_executable(write_test_clip write_test_clip.cpp)
target_link_libraries(write_test_clip PRIVATE opencv_core opencv_imgproc opencv_videoio
  SQLite::SQLite3)
add_test(NAME dashboard_history
  COMMAND ${CMAKE_COMMAND} -E env P2CWS_BIN=${CMAKE_BINARY_DIR}/p2cws
          P2CWS_CLIP_WRITER=$<TARGET_FILE:write_test_clip> P2CWS_SOURCE_DIR=${CMAKE_SOURCE_DIR}
          P2CWS_MODEL_PATH=${P2CWS_MODEL_DIR}/centernet.onnx
          NODE_PATH=${P2CWS_UI_NODE_MODULES} P2CWS_DEMO_VIDEO_PATH=${P2CWS_DEMO_VIDEO}
          ${P2CWS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/history_test.mjs)
set_tests_properties(dashboard_history PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
