# The conflict record (docs/ANALYTICS.md): conflicts, their 100 ms samples and the 15-minute
# volumes made from the warning engine's events and the frames (ConflictRecorder, no I/O), and
# the SQLite store that keeps them (ConflictStore, its own writer thread). Depends on core only.
add_library(p2cws_analytics
  conflict_record.cpp
  conflict_recorder.cpp
  conflict_store.cpp
)
target_link_libraries(p2cws_analytics
  PUBLIC p2cws_core opencv_core nlohmann_json::nlohmann_json
  PRIVATE SQLite::SQLite3 spdlog::spdlog Threads::Threads)
