// `p2cws site from-mapem --mapem FILE --out SITE.yaml`: lanes (with `next` from the MAPEM's
// connections and maneuvers), stop lines, crosswalks and signal groups of an intersection from
// an ETSI MAPEM (a UPER file or a pcap of GeoNetworking / BTP packets). See docs/V2X.md.
#include <cstdio>

#include "cli/command.h"
#include "core/error.h"
#include "v2x/mapem_site.h"

namespace p2cws::cli {
namespace {

struct FromMapemArgs {
  std::string mapem, out;
  int intersection = -1;
  std::vector<int> image_size;
};

CommandRegistrar reg("site from-mapem", [](CLI::App& app) {
  auto* grp = SubcommandGroup(app, "site", "Site files (docs/SITE.md)");
  auto a = std::make_shared<FromMapemArgs>();
  auto* cmd = grp->add_subcommand(
      "from-mapem", "Write a site file's lanes, crosswalks and signal groups from a MAPEM");
  cmd->add_option("--mapem", a->mapem, "UPER MAPEM file, or a pcap of GN/BTP packets")->required();
  cmd->add_option("--out", a->out, "Site YAML to write")->required();
  cmd->add_option("--intersection", a->intersection,
                  "IntersectionID to take (default: the MAPEM's first intersection)");
  cmd->add_option("--image-size", a->image_size, "Camera frame size W H (image_size_px)")
      ->expected(2)
      ->check(CLI::Range(16, 16384));
  cmd->callback([a] {
    std::optional<std::pair<int, int>> size;
    if (a->image_size.size() == 2) size = std::make_pair(a->image_size[0], a->image_size[1]);
    std::optional<int> id;
    if (a->intersection >= 0) id = a->intersection;
    const v2x::SiteFromMapem s = v2x::WriteSiteFromMapem(a->mapem, a->out, id, size);
    size_t connectors = 0;
    for (const auto& l : s.lanes) connectors += l.maneuver.empty() ? 0 : 1;
    std::printf(
        "%s: intersection %d (%s): %zu lanes (%zu connectors), %zu crosswalks, %d other "
        "lanes skipped -> %s\n",
        a->mapem.c_str(), s.intersection_id, s.name.c_str(), s.lanes.size(), connectors,
        s.crosswalks.size(), s.skipped_lanes, a->out.c_str());
  });
});

}  // namespace
}  // namespace p2cws::cli
