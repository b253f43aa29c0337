# Evaluations that are not a stage of the pipeline: the labelled orientation datasets and their
# loaders, per-frame and per-track orientation scores, angle calibration, plots, and the work
# behind `p2cws eval orientation` and `p2cws orientation` (docs/ORIENTATION.md).
add_library(p2cws_eval
  orientation_dataset.cpp
  orientation_eval.cpp
  orientation_eval_run.cpp
  orientation_image.cpp
  orientation_plot.cpp
  orientation_track_eval.cpp
)
target_link_libraries(p2cws_eval
  PUBLIC p2cws_core p2cws_orientation p2cws_pipeline opencv_core nlohmann_json::nlohmann_json
  PRIVATE p2cws_io p2cws_pose opencv_imgproc opencv_imgcodecs opencv_videoio)
