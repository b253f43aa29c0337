// `p2cws site check --site S [--image F --out overlay.png]`: validates a site file, prints what
// it holds (and the homography's reprojection error), and draws its overlay on a frame.
#include <cstdio>

#include "cli/command.h"
#include "runner/site_check.h"

namespace p2cws::cli {
namespace {

struct SiteArgs {
  std::string site, image, out;
  bool json = false;
};

CommandRegistrar reg("site", [](CLI::App& app) {
  auto* grp = SubcommandGroup(app, "site", "Site files (docs/SITE.md)");
  auto a = std::make_shared<SiteArgs>();
  auto* cmd = grp->add_subcommand(
      "check", "Validate a site file, print its contents and reprojection error, draw it");
  cmd->add_option("--site", a->site, "Site file")->required();
  cmd->add_option("--image", a->image, "A frame of the camera (image or video: its first frame)");
  cmd->add_option("--out", a->out, "With --image: write the overlay here (PNG/JPEG)");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->callback([a] {
    const nlohmann::json j = runner::CheckSite(a->site, a->image, a->out);
    if (a->json) {
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    std::printf("%s: OK (%s, %dx%d px)\n", a->site.c_str(), j["name"].get<std::string>().c_str(),
                j["image_size_px"][0].get<int>(), j["image_size_px"][1].get<int>());
    std::printf("  crosswalks %zu (entrances %d), regions %zu, roads %zu, lanes %zu\n",
                j["crosswalks"].size(), j["entrances"].get<int>(), j["regions"].size(),
                j["roads"].size(), j["lanes"].size());
    if (j.contains("ground_plane")) {
      std::printf("  ground plane: %d point pairs, reprojection error RMS %.3f m, max %.3f m\n",
                  j["ground_plane"]["points"].get<int>(),
                  j["ground_plane"]["rms_error_m"].get<double>(),
                  j["ground_plane"]["max_error_m"].get<double>());
    } else {
      std::printf("  no ground plane: distances by eq. (5) (Table I heights); no warnings\n");
    }
    if (!a->out.empty()) std::printf("  overlay: %s\n", a->out.c_str());
  });
});

}  // namespace
}  // namespace p2cws::cli
