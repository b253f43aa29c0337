// p2cws — predictive pedestrian collision warning service. See README.md and `p2cws --help`.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>

#include "cli/command.h"
#include "core/error.h"

namespace p2cws::cli {
std::vector<CommandEntry>& CommandRegistry() {
  static std::vector<CommandEntry> registry;
  return registry;
}
CLI::App* SubcommandGroup(CLI::App& app, const std::string& name, const std::string& description) {
  const auto found = app.get_subcommands([&](CLI::App* s) { return s->get_name() == name; });
  if (!found.empty()) return found.front();
  auto* group = app.add_subcommand(name, description);
  group->require_subcommand(1);
  return group;
}
int& ExitCode() {
  static int code = 0;
  return code;
}
}  // namespace p2cws::cli

int main(int argc, char** argv) {
  // Logs go to stderr so that stdout carries only results (--json output stays parseable).
  spdlog::set_default_logger(spdlog::stderr_color_mt("p2cws"));
  CLI::App app{
      "P2CWS: predictive pedestrian collision warning service for road-side units.\n"
      "Watches a crossing through a CCTV camera, detects and tracks road users, estimates 3D\n"
      "pedestrian pose, predicts crossing intention and warns approaching vehicles."};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--log-level) may follow the subcommand
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")
      ->capture_default_str();
  app.set_version_flag("--version", std::string("p2cws 0.1.0"));

  auto& registry = p2cws::cli::CommandRegistry();
  std::sort(registry.begin(), registry.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  for (auto& entry : registry) entry.fn(app);

  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(log_level)); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version exit 0; every command-line mistake is a user error: exit 2, like a
    // bad file (CLI11's own codes, 100+, would mean nothing to a caller).
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const p2cws::core::Error& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("unexpected error: {}", e.what());
    return 3;
  }
  return p2cws::cli::ExitCode();
}
