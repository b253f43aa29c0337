# The conflict report (`p2cws report`, docs/ANALYTICS.md "The report"): reads conflict databases
# (SQLite files, or the city's PostgreSQL database that `p2cws collect` fills), makes the figures
# (our own SVG chart writer; heatmaps with OpenCV) and writes report.html beside them.
# Depends on core only.
add_library(p2cws_report
  time_range.cpp
  load.cpp
  load_postgres.cpp
  svg_chart.cpp
  figures.cpp
  heatmap.cpp
  report.cpp
)
target_link_libraries(p2cws_report PUBLIC p2cws_core opencv_core
  PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
