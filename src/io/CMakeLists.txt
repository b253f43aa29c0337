add_library(p2cws_io video_source.cpp jsonl_writer.cpp annotate.cpp annotated_video.cpp privacy.cpp clip_writer.cpp
  vehicle_report.cpp)
target_link_libraries(p2cws_io PUBLIC p2cws_core opencv_videoio opencv_imgcodecs opencv_imgproc
  nlohmann_json::nlohmann_json Threads::Threads)
