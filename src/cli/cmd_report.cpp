// `p2cws report --db FILE.sqlite [--db FILE2.sqlite ...] --out DIR [--from T --to T]`: writes
// DIR/report.html and its figures from one or more conflict databases (docs/ANALYTICS.md,
// "The report"). `--postgres URI` reads the city database of `p2cws collect` (merged with any
// --db files).
//
// Exit status: 0 written, 2 a bad database, option or time (the message names it).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/command.h"
#include "report/report.h"

namespace p2cws::cli {
namespace {

struct ReportArgs {
  std::vector<std::string> db;
  std::string postgres, out, from, to;
};

CommandRegistrar reg("report", [](CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "report", "Write an HTML report (figures, most severe conflicts) of conflict databases");
  auto a = std::make_shared<ReportArgs>();
  cmd->add_option("--db", a->db, "Conflict database (SQLite; repeat to merge several RSUs)");
  cmd->add_option("--postgres", a->postgres,
                  "City conflict database (PostgreSQL URI, `p2cws collect`)");
  cmd->add_option("--out", a->out, "Output folder (report.html and its figures)")->required();
  cmd->add_option("--from", a->from,
                  "Start, included (ISO 8601 UTC: 2026-01-01, 2026-01-01T08:00[:00][Z])");
  cmd->add_option("--to", a->to, "End, excluded (ISO 8601 UTC)");
  cmd->callback([a] {
    report::ReportOptions o;
    o.sqlite_paths = a->db;
    o.postgres_uri = a->postgres;
    o.out_dir = a->out;
    o.range = report::ParseTimeRange(a->from, a->to);
    const report::ReportSummary s = report::WriteReport(o);
    std::printf("%s: %d conflicts (%d advisory, %d warning, %d imminent), %zu figures\n",
                s.html_path.c_str(), s.conflicts, s.by_level[0], s.by_level[1], s.by_level[2],
                s.figure_files.size());
    for (const auto& n : s.notes) std::fprintf(stderr, "p2cws report: %s\n", n.c_str());
  });
});

}  // namespace
}  // namespace p2cws::cli
