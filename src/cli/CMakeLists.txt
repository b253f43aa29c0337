# Every cmd_*.cpp registers one subcommand (see command.h): parse, call one library function,
# print.
file(GLOB P2CWS_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(p2cws main.cpp progress.cpp ${P2CWS_CLI_COMMANDS})
set_target_properties(p2cws PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(p2cws PRIVATE p2cws_core p2cws_io p2cws_site p2cws_nn p2cws_detect
  p2cws_track p2cws_pose p2cws_orientation p2cws_features p2cws_warn p2cws_v2x p2cws_v2x_security p2cws_pipeline
  p2cws_eval p2cws_runner p2cws_service p2cws_report p2cws_collect CLI11::CLI11 nlohmann_json::nlohmann_json)
if(P2CWS_WITH_TORCH)
  target_link_libraries(p2cws PRIVATE p2cws_intent)
endif()
