// `p2cws collect --mqtt-host H --mqtt-port P --topic 'city/rsu/+/conflicts' --postgres URI
//  [--client-id ID] [--run-for S]`: stores the RSUs' conflict records from the city broker in
// PostgreSQL, once per (rsu_id, conflict_id) (docs/ANALYTICS.md, "City database"). Runs until
// SIGTERM / SIGINT or --run-for, then prints a JSON summary (stored, duplicates, rejected by
// reason).
//
// Exit status: 0 stopped with everything stored, 1 stopped with records it could not store
// (PostgreSQL down at the exit), 2 a bad option or a first PostgreSQL connection that failed.
#include <cstdio>
#include <memory>

#include "cli/command.h"
#include "collect/collector.h"

namespace p2cws::cli {
namespace {

CommandRegistrar reg("collect", [](CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "collect", "Store the RSUs' conflict records from the city MQTT broker in PostgreSQL");
  auto o = std::make_shared<collect::CollectOptions>();
  cmd->add_option("--mqtt-host", o->mqtt_host, "City broker host")->capture_default_str();
  cmd->add_option("--mqtt-port", o->mqtt_port, "City broker port")->capture_default_str();
  cmd->add_option("--topic", o->topic, "Topic filter of the conflict records (QoS 1)")
      ->capture_default_str();
  cmd->add_option("--postgres", o->postgres_uri,
                  "PostgreSQL URI, e.g. postgresql://collect@db.example.city/p2cws")
      ->required();
  cmd->add_option("--client-id", o->client_id,
                  "MQTT client id; the broker keeps this session's queue while we are away")
      ->capture_default_str();
  cmd->add_option("--run-for", o->run_for_s, "Stop after this many seconds (tests, soak)")
      ->check(CLI::PositiveNumber);
  cmd->callback([o] {
    const collect::CollectSummary s = collect::RunCollector(*o);
    std::printf("%s\n", collect::ToJson(s).dump(2).c_str());
    if (s.unstored_at_exit > 0) ExitCode() = 1;
  });
});

}  // namespace
}  // namespace p2cws::cli
