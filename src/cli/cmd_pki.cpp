// `p2cws pki init --out DIR [--valid-days N] [--region LAT,LON,RADIUS_M] [--its-aids LIST]`: a
// test PKI for labs and tests (v2x/security/pki.h, docs/V2X.md "Security"): DIR/root.cert,
// aa.cert, at.cert (EtsiTs103097Certificate, COER) and root.key, aa.key, at.key (PEM PKCS#8,
// P-256, mode 0600); the AT (ITS-AIDs 36, 37, 639, or --its-aids: 137,138 for a traffic-light
// controller in a lab) issued by the AA, the AA by the root. Prints the HashedId8s.
//
// Exit status: 0, or 2 for bad options / a folder that cannot be written.
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "v2x/security/pki.h"

namespace p2cws::cli {
namespace {
CommandRegistrar reg("pki", [](CLI::App& app) {
  CLI::App* group = SubcommandGroup(app, "pki", "Test PKI for signed V2X (IEEE 1609.2)");
  auto* cmd = group->add_subcommand("init", "Create a root CA, an AA and an authorization ticket");
  auto o = std::make_shared<v2x::sec::TestPkiOptions>();
  auto region = std::make_shared<std::string>();
  auto aids = std::make_shared<std::string>();
  cmd->add_option("--out", o->out_dir, "Folder for the certificates and keys")->required();
  cmd->add_option("--valid-days", o->valid_days,
                  "Validity of the AT in days (the AA gets twice, the root four times)")
      ->capture_default_str();
  cmd->add_option("--region", *region,
                  "Circular region LAT,LON,RADIUS_M of the AA and the AT (default: none)");
  cmd->add_option("--its-aids", *aids,
                  "ITS-AIDs of the AT, comma-separated, from 36 (CAM), 37 (DENM), 639 (CPM), "
                  "137 (SPATEM), 138 (MAPEM); 137,138 make a traffic-light controller's AT "
                  "(default: 36,37,639, the road-side unit's)");
  cmd->callback([o, region, aids] {
    if (!region->empty()) o->region = v2x::sec::ParseTestPkiRegion(*region);
    if (!aids->empty()) o->at_its_aids = v2x::sec::ParseItsAids(*aids);
    const v2x::sec::TestPkiResult r = v2x::sec::CreateTestPki(*o);
    std::cout << "root.cert " << v2x::sec::Hex(r.root_id) << "\n"
              << "aa.cert   " << v2x::sec::Hex(r.aa_id) << "\n"
              << "at.cert   " << v2x::sec::Hex(r.at_id) << "  valid "
              << v2x::sec::Time32ToIso(r.at_start_time32) << " .. "
              << v2x::sec::Time32ToIso(r.at_end_time32) << "\n"
              << "written to " << r.dir << " (keys mode 0600)\n";
  });
});
}  // namespace
}  // namespace p2cws::cli
