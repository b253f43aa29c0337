// `p2cws scenarios --dir DIR [--json] [--pcap OUT.pcap]`: plays every *.yaml conflict scenario
// in DIR through the warning engine and prints the table (or one JSON object) of
// docs/WARNINGS.md; with --pcap also writes the DENMs and CPMs the RSU would have sent
// (runner/v2x_publisher.h; scenario time as message time, the site origin at --origin).
//
// Exit status: 0 when every scenario passes, 1 when one fails, 2 when a file could not be
// loaded (the others still run and are reported) or DIR is not a directory of *.yaml files.
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "core/error.h"
#include "runner/v2x_publisher.h"
#include "warn/scenario_bench.h"

namespace p2cws::cli {
namespace {
CommandRegistrar reg("scenarios", [](CLI::App& app) {
  auto* cmd = app.add_subcommand("scenarios", "Run the collision-warning scenario bench");
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--dir", *dir, "Folder of scenario *.yaml files")->required();
  cmd->add_flag("--json", *json, "Print one JSON object instead of the table");
  auto v2x = std::make_shared<runner::V2xOutOptions>();
  v2x->origin = {48.137154, 11.576124, 520.0};
  auto origin = std::make_shared<std::vector<double>>();
  cmd->add_option("--pcap", v2x->pcap,
                  "Also write the DENMs / CPMs the RSU would send (GeoNetworking over Ethernet; "
                  "tshark decodes it), scenarios played one after the other");
  cmd->add_option("--origin", *origin,
                  "WGS84 lat lon [alt] of the scenarios' metre origin (default 48.137154 "
                  "11.576124 520)")
      ->expected(2, 3);
  auto security = std::make_shared<std::string>();
  cmd->add_option("--security", *security,
                  "Sign the --pcap messages (IEEE 1609.2): folder with at.cert, at.key, root.cert, "
                  "aa.cert (p2cws pki init); stamped from now");
  cmd->add_option("--station-id", v2x->station_id, "The RSU's ITS station id")
      ->capture_default_str();
  cmd->callback([dir, json, v2x, origin, security] {
    if (!security->empty()) {
      if (v2x->pcap.empty()) throw core::Error("--security signs the --pcap messages: give one");
      v2x->security = runner::SecurityFromDir(*security);
    }
    if (!origin->empty()) {
      v2x->origin = {(*origin)[0], (*origin)[1], origin->size() > 2 ? (*origin)[2] : 0.0};
      if (!core::ValidGeoPosition(v2x->origin)) throw core::Error("--origin: not a WGS84 position");
    }
    const warn::BenchReport report = warn::RunScenarioDir(*dir);
    if (*json) {
      std::cout << warn::BenchReportJson(report).dump(2) << "\n";
    } else {
      std::cout << warn::FormatBenchTable(report);
    }
    for (const auto& r : report.results) {
      if (!r.error.empty()) std::cerr << "p2cws scenarios: " << r.error << "\n";
    }
    if (!v2x->pcap.empty()) {
      const auto st = runner::ScenariosToV2x(*dir, *v2x);
      std::cerr << "p2cws scenarios: " << st["denm_sent"] << " DENMs and " << st["cpm_sent"]
                << " CPMs written to " << v2x->pcap << " (" << st["security"].get<std::string>()
                << ")\n";
    }
    ExitCode() = report.errors > 0 ? 2 : report.failed > 0 ? 1 : 0;
  });
});
}  // namespace
}  // namespace p2cws::cli
