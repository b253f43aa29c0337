# The per-frame pipeline (detect -> track -> pose -> scene -> intent -> warn), its config loader,
# the detect-ahead second thread and the OBU / camera vehicle pairing (docs/ARCHITECTURE.md).
add_library(p2cws_pipeline pipeline.cpp pipeline_config.cpp detect_ahead.cpp fusion.cpp)
target_link_libraries(p2cws_pipeline
  PUBLIC p2cws_core p2cws_detect p2cws_track p2cws_pose p2cws_site p2cws_orientation
         p2cws_features p2cws_io p2cws_warn Threads::Threads
  PRIVATE yaml-cpp spdlog::spdlog)
if(P2CWS_WITH_TORCH)
  target_link_libraries(p2cws_pipeline PUBLIC p2cws_intent)
endif()
