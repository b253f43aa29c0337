# Conflict report (src/report): the SQLite loader (schema check, time range, merge, bad files),
# the figures' numbers, the ground-plane mappings of the heatmaps, the page, and the
# `p2cws report` command (env P2CWS_BIN; the p2cws target is built first). The tests build their
# databases with the schema of docs/ANALYTICS.md (report_test_db.h).
p2cws_add_test(test_report
  SOURCES test_time_range.cpp test_load.cpp test_figures.cpp test_heatmap.cpp test_report.cpp
          test_report_cli.cpp
  LIBS p2cws_report SQLite::SQLite3 opencv_core opencv_imgproc opencv_imgcodecs)
add_dependencies(test_report p2cws)
