// `p2cws info`: where the service looks for models, data and the demo video, and what it finds.
#include <iostream>

#include "cli/command.h"
#include "core/paths.h"
#include "nn/isa.h"

namespace p2cws::cli {
namespace {
CommandRegistrar reg("info", [](CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Show model, data and demo-video locations");
  cmd->callback([] {
    auto show = [](const char* what, const std::string& path) {
      std::cout << what << ": " << path << (core::FileExists(path) ? "" : "  (missing)") << "\n";
    };
    show("model dir  (P2CWS_MODEL_DIR) ", core::ModelDir());
    show("data dir   (P2CWS_DATA_DIR)  ", core::DataDir());
    show("demo video (P2CWS_DEMO_VIDEO)", core::DemoVideo());
    std::cout << "nn kernels (P2CWS_NN_ISA)    : " << nn::DescribeIsas() << "\n";
  });
});
}  // namespace
}  // namespace p2cws::cli
