// `p2cws serve --config service.yaml`: the road-side unit service (docs/SERVICE.md). Runs until
// SIGTERM / SIGINT (or --run-for), then prints a JSON summary.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "service/serve.h"

namespace p2cws::cli {
namespace {

struct ServeArgs {
  std::string config;
  double run_for_s = 0;
  int http_port = -1;
};

void ServeMain(const ServeArgs& a) {
  service::ServeConfig c = service::LoadServeConfig(a.config);
  if (a.run_for_s > 0) c.run_for_s = a.run_for_s;
  if (a.http_port >= 0) c.http.port = a.http_port;
  const nlohmann::json j = service::RunService(c);
  std::printf("%s\n", j.dump(2).c_str());
}

CommandRegistrar reg("serve", [](CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  auto* cmd = app.add_subcommand(
      "serve", "Run the road-side unit service: live camera, MQTT, dashboard (docs/SERVICE.md)");
  cmd->add_option("--config", a->config, "Service config YAML (see configs/service.yaml)")
      ->required();
  cmd->add_option("--run-for", a->run_for_s, "Stop after this many seconds (tests, soak)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--http-port", a->http_port, "Override http.port (0: any free port)");
  cmd->callback([a] { ServeMain(*a); });
});

}  // namespace
}  // namespace p2cws::cli
