if(NOT TARGET p2cws_intent)
  return()  # P2CWS_WITH_TORCH=OFF
endif()
p2cws_add_test(test_intent_windowing SOURCES test_windowing.cpp LIBS p2cws_intent)
p2cws_add_test(test_intent_model SOURCES test_intent_model.cpp LIBS p2cws_intent)
p2cws_add_test(test_intent_cli SOURCES test_cli_intent.cpp
  LIBS p2cws_intent p2cws_features nlohmann_json::nlohmann_json)
add_dependencies(test_intent_cli p2cws)  # runs the binary (env P2CWS_BIN)
p2cws_add_test(test_intent_live SOURCES test_live_intent.cpp LIBS p2cws_intent)
