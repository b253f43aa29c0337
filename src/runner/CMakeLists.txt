# The one runner: a source through the pipeline into sinks, offline (`p2cws run`, every frame)
# or live (`p2cws serve`); the capture / worker / publisher threads (Runtime), the sinks shared
# by both (JSON Lines, CSV, events, annotated video, V2X, the conflict record, summary), OBU replay, `extract`, the
# scenario bench's V2X output and `site check` (docs/ARCHITECTURE.md).
add_library(p2cws_runner run.cpp runner.cpp sinks.cpp extract.cpp runtime.cpp v2x_publisher.cpp
  site_check.cpp conflict_sink.cpp)
target_link_libraries(p2cws_runner
  PUBLIC p2cws_core p2cws_pipeline p2cws_io p2cws_site p2cws_features p2cws_warn p2cws_v2x p2cws_v2x_security p2cws_analytics
         nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE p2cws_track yaml-cpp spdlog::spdlog opencv_imgcodecs)
