// Subcommand registry for the `p2cws` executable. Each src/cli/cmd_*.cpp file defines one
// subcommand and registers it with a static CommandRegistrar; main() builds the CLI11 app from
// the registry, so adding a command never touches main.cpp.
//
//   static p2cws::cli::CommandRegistrar reg("track", [](CLI::App& app) {
//     auto* cmd = app.add_subcommand("track", "Track detections (MOTChallenge in/out)");
//     ...
//     cmd->callback([=] { ... });   // throw p2cws::core::Error on bad user input
//   });
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace p2cws::cli {

using RegisterFn = std::function<void(CLI::App&)>;

struct CommandEntry {
  std::string name;
  RegisterFn fn;
};

std::vector<CommandEntry>& CommandRegistry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, RegisterFn fn) {
    CommandRegistry().push_back({std::move(name), std::move(fn)});
  }
};

// The subcommand group `name` of `app` (e.g. "eval"), created on first use with
// require_subcommand(1); several cmd_*.cpp files add their children to the same group.
CLI::App* SubcommandGroup(CLI::App& app, const std::string& name, const std::string& description);

// Exit code a callback may set for "ran, but the result is a failure" (e.g. eval below floor).
int& ExitCode();

}  // namespace p2cws::cli
