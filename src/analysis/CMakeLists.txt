# Scene analysis: head/body orientation (eqs. 3-4), its evaluation and calibration, and the
# loaders of labelled orientation data (docs/ORIENTATION.md). Depends on core and site.
add_library(p2cws_analysis
  orientation.cpp
  orientation_dataset.cpp
  orientation_eval.cpp
  orientation_plot.cpp
  pcnc_features.cpp
  metric_features.cpp
  track_features.cpp
)
target_link_libraries(p2cws_analysis
  PUBLIC p2cws_core p2cws_site opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json)
