# The conflict report (`p2cws report`, docs/ANALYTICS.md "The report"): reads conflict databases
# (SQLite today; the loader is an interface so that PostgreSQL can be added), makes the figures
# (our own SVG chart writer; heatmaps with OpenCV) and writes report.html beside them.
# Depends on core only.
add_library(p2cws_report
  time_range.cpp
  load.cpp
  svg_chart.cpp
  figures.cpp
  heatmap.cpp
  report.cpp
)
target_link_libraries(p2cws_report PUBLIC p2cws_core opencv_core
  PRIVATE SQLite::SQLite3 opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
