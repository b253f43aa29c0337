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
  const service::ServeSummary s = service::RunService(c);
  nlohmann::json j = {
      {"stop_reason", s.stop_reason},
      {"wall_s", s.wall_s},
      {"frames",
       {{"captured", s.runtime.frames_in},
        {"processed", s.runtime.frames_processed},
        {"dropped_capture", s.runtime.dropped_capture},
        {"dropped_publish", s.runtime.dropped_publish},
        {"failed", s.runtime.process_failures}}},
      {"latency_ms", {{"p50", s.runtime.latency_p50_ms}, {"p99", s.runtime.latency_p99_ms}}},
      {"camera",
       {{"decode_failures", s.source.decode_failures},
        {"reconnects", s.source.reconnects},
        {"stale_frames", s.source.stale_frames},
        {"loops", s.source.loops}}},
      {"warnings_emitted", s.warnings_emitted},
      {"mqtt",
       {{"sent", s.mqtt.warnings_sent},
        {"acked", s.mqtt.warnings_acked},
        {"expired", s.mqtt.warnings_expired},
        {"connects", s.mqtt.connects},
        {"glass_to_mqtt_ms",
         {{"p50", s.mqtt.glass_to_mqtt_p50_ms}, {"p99", s.mqtt.glass_to_mqtt_p99_ms}}}}},
      {"vehicle_reports",
       {{"received", s.reports.received},
        {"accepted", s.reports.accepted},
        {"rejected", s.reports.Rejected()}}}};
  if (!s.v2x.is_null()) j["v2x"] = s.v2x;
  if (!s.pipeline.is_null()) j["pipeline"] = s.pipeline;
  j["peak_rss_mb"] = s.peak_rss_mb;
  std::printf("%s\n", j.dump(2).c_str());
}

CommandRegistrar reg("serve", [](CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  auto* cmd = app.add_subcommand(
      "serve", "Run the road-side unit service: live camera, MQTT, dashboard (docs/SERVICE.md)");
  cmd->add_option("--config", a->config, "Service config YAML (see configs/service.yaml)")
      ->required();
  cmd->add_option("--run-for", a->run_for_s, "Stop after this many seconds (tests, soak)");
  cmd->add_option("--http-port", a->http_port, "Override http.port (0: any free port)");
  cmd->callback([a] { ServeMain(*a); });
});

}  // namespace
}  // namespace p2cws::cli
