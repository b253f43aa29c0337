# The dashboard in headless Debian Chromium (tests/dashboard/ui_test.mjs, playwright-core from
# the npm cache that scripts/setup.sh fills). Needs the p2cws binary.
set(P2CWS_UI_NODE_MODULES "$ENV{HOME}/.cache/p2cws/npm/ui-test/node_modules" CACHE PATH
    "node_modules holding playwright-core for the dashboard test")
find_program(P2CWS_NODE node)
if(NOT P2CWS_NODE)
  message(STATUS "dashboard test: node not found, not added")
  return()
endif()
add_test(NAME dashboard_ui
  COMMAND ${CMAKE_COMMAND} -E env P2CWS_BIN=${CMAKE_BINARY_DIR}/p2cws
          NODE_PATH=${P2CWS_UI_NODE_MODULES}
          ${P2CWS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/ui_test.mjs)
set_tests_properties(dashboard_ui PROPERTIES TIMEOUT 180)
