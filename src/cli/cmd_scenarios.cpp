// `p2cws scenarios --dir DIR [--json]`: plays every *.yaml conflict scenario in DIR through the
// warning engine and prints the table (or one JSON object) of docs/WARNINGS.md.
//
// Exit status: 0 when every scenario passes, 1 when one fails, 2 when a file could not be
// loaded (the others still run and are reported) or DIR is not a directory of *.yaml files.
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "warn/scenario_bench.h"

namespace p2cws::cli {
namespace {
CommandRegistrar reg("scenarios", [](CLI::App& app) {
  auto* cmd = app.add_subcommand("scenarios", "Run the collision-warning scenario bench");
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--dir", *dir, "Folder of scenario *.yaml files")->required();
  cmd->add_flag("--json", *json, "Print one JSON object instead of the table");
  cmd->callback([dir, json] {
    const warn::BenchReport report = warn::RunScenarioDir(*dir);
    if (*json) {
      std::cout << warn::BenchReportJson(report).dump(2) << "\n";
    } else {
      std::cout << warn::FormatBenchTable(report);
    }
    for (const auto& r : report.results) {
      if (!r.error.empty()) std::cerr << "p2cws scenarios: " << r.error << "\n";
    }
    ExitCode() = report.errors > 0 ? 2 : report.failed > 0 ? 1 : 0;
  });
});
}  // namespace
}  // namespace p2cws::cli
