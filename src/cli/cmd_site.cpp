// `p2cws site check --site S [--image F --out overlay.png]`: validates a site file, prints what
// it holds (and the homography's reprojection error), and draws its overlay on a frame. For a
// multi-camera site: `--image ID=F` per camera and `--out DIR` (DIR/ID.png per camera).
#include <cstdio>

#include "cli/command.h"
#include "runner/site_check.h"

namespace p2cws::cli {
namespace {

void PrintGround(const nlohmann::json& j, const char* indent) {
  if (j.contains("ground_plane")) {
    std::printf("%sground plane: %d point pairs, reprojection error RMS %.3f m, max %.3f m\n",
                indent, j["ground_plane"]["points"].get<int>(),
                j["ground_plane"]["rms_error_m"].get<double>(),
                j["ground_plane"]["max_error_m"].get<double>());
  } else {
    std::printf("%sno ground plane: distances by eq. (5) (Table I heights); no warnings\n", indent);
  }
}

std::string Ids(const nlohmann::json& list) {
  std::string s;
  for (const auto& id : list) s += (s.empty() ? "" : ", ") + id.get<std::string>();
  return s.empty() ? "-" : s;
}

void PrintMultiCamera(const runner::SiteCheckRequest& r, const nlohmann::json& j) {
  std::printf("%s: OK (%s, %zu cameras)\n", r.site.c_str(), j["name"].get<std::string>().c_str(),
              j["cameras"].size());
  std::printf("  crosswalks %zu (entrances %d), roads %zu, lanes %zu\n", j["crosswalks"].size(),
              j["entrances"].get<int>(), j["roads"].size(), j["lanes"].size());
  for (const auto& c : j["cameras"]) {
    std::printf("  camera %s: %dx%d px, sees %.0f m2 of ground; crosswalks: %s\n",
                c["id"].get<std::string>().c_str(), c["image_size_px"][0].get<int>(),
                c["image_size_px"][1].get<int>(), c["footprint_area_m2"].get<double>(),
                Ids(c["crosswalks"]).c_str());
    PrintGround(c, "    ");
    if (c.contains("overlay"))
      std::printf("    overlay: %s\n", c["overlay"].get<std::string>().c_str());
  }
  for (const auto& o : j["overlaps"])
    std::printf("  overlap %s / %s: %.0f m2\n", o["cameras"][0].get<std::string>().c_str(),
                o["cameras"][1].get<std::string>().c_str(), o["area_m2"].get<double>());
  if (j["overlaps"].empty() && j["cameras"].size() > 1)
    std::printf("  no two cameras see the same ground (nobody is handed over between views)\n");
}

CommandRegistrar reg("site", [](CLI::App& app) {
  auto* grp = SubcommandGroup(app, "site", "Site files (docs/SITE.md)");
  auto r = std::make_shared<runner::SiteCheckRequest>();
  auto json = std::make_shared<bool>(false);
  auto* cmd = grp->add_subcommand(
      "check", "Validate a site file, print its contents and reprojection error, draw it");
  cmd->add_option("--site", r->site, "Site file")->required();
  cmd->add_option("--image", r->images,
                  "A frame of the camera (image or video: its first frame); a multi-camera site: "
                  "ID=FILE, once per camera");
  cmd->add_option("--out", r->out,
                  "With --image: write the overlay here (PNG/JPEG); a multi-camera site: a "
                  "folder, one ID.png per camera");
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([r, json] {
    const nlohmann::json j = runner::CheckSite(*r);
    if (*json) {
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    if (j.contains("cameras")) {
      PrintMultiCamera(*r, j);
      return;
    }
    std::printf("%s: OK (%s, %dx%d px)\n", r->site.c_str(), j["name"].get<std::string>().c_str(),
                j["image_size_px"][0].get<int>(), j["image_size_px"][1].get<int>());
    std::printf("  crosswalks %zu (entrances %d), regions %zu, roads %zu, lanes %zu\n",
                j["crosswalks"].size(), j["entrances"].get<int>(), j["regions"].size(),
                j["roads"].size(), j["lanes"].size());
    PrintGround(j, "  ");
    if (!r->out.empty() && !r->images.empty()) std::printf("  overlay: %s\n", r->out.c_str());
  });
});

}  // namespace
}  // namespace p2cws::cli
