// `p2cws report`: the traffic engineer's page of a conflict database (docs/ANALYTICS.md,
// "The report").
//
//   Input:  ReportOptions: SQLite files and / or the city's PostgreSQL database (all merged), the
//   output
//           folder, the time range [from, to) on start_unix_ms / bucket_unix_ms.
//   Output: out_dir/report.html and its figures beside it (SVG charts, PNG heatmaps); the
//           page is self-contained apart from those files. An empty range still gives every
//           chart (empty axes) and says "no conflicts in this range".
//   Errors: core::Error naming the file or option (a bad database, --postgres unreachable,
//           an output folder that cannot be written).
#pragma once

#include <string>
#include <vector>

#include "report/figures.h"
#include "report/heatmap.h"
#include "report/load.h"
#include "report/time_range.h"

namespace p2cws::report {

struct ReportOptions {
  std::vector<std::string> sqlite_paths;  // --db, in order
  std::string postgres_uri;               // --postgres (read first, then the --db files)
  std::string out_dir;                    // --out
  TimeRange range;                        // --from / --to
  size_t most_severe_rows = 20;           // the table's length
  FigureConfig figures;
  HeatmapConfig heatmap;
};

struct ReportSummary {
  std::string html_path;
  std::vector<std::string> figure_files;  // names in out_dir, in page order
  int conflicts = 0;
  LevelCounts by_level{};
  size_t count_rows = 0;
  size_t cameras = 0;
  int duplicates_dropped = 0;
  std::vector<std::string> notes;  // what could not be drawn (also on the page)
};

ReportSummary WriteReport(const ReportOptions& options);

// The page and figures for data already loaded (WriteReport = load + merge + this).
ReportSummary WriteReportFor(const ConflictData& data, const ReportOptions& options);

}  // namespace p2cws::report
