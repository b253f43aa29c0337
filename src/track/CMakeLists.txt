# Multi-object tracking (SORT and the default tracker) and MOT metrics; see docs/TRACKING.md.
add_library(p2cws_track
  default_tracker.cpp
  kalman_box_filter.cpp
  mot_runner.cpp
  linear_assignment.cpp
  mot_format.cpp
  mot_metrics.cpp
  sort_tracker.cpp
  static_filter.cpp
  track_internal.cpp
  tracker_config.cpp
)
target_link_libraries(p2cws_track PUBLIC p2cws_core opencv_core yaml-cpp)
