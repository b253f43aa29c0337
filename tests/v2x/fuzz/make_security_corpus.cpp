// Writes the seed corpus of the security fuzz targets (tests/v2x/fuzz/corpus/certificate and
// secured_data): the test PKI's certificates (with and without a region) and signed CAM, DENM
// and CPM packets (certificate and digest signers). Run once after a codec change and commit:
//   cmake --build build --target v2x_make_security_corpus
//   build/tests/v2x/v2x_make_security_corpus tests/v2x/fuzz/corpus
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "v2x/geonet.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"

using namespace p2cws::v2x;

namespace {

std::string g_root;

void Put(const std::string& target, const std::string& name, const std::vector<uint8_t>& b) {
  const std::string dir = g_root + "/" + target;
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/" + name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  g_root = argv[1];
  const int64_t t0 = 1780272000000000;  // 2026-06-01
  const std::string tmp = std::filesystem::temp_directory_path() / "p2cws_sec_corpus";
  int n = 0;
  for (int with_region = 0; with_region < 2; ++with_region) {
    sec::TestPkiOptions o;
    o.out_dir = tmp + std::to_string(with_region);
    o.now_utc_us = t0;
    if (with_region) o.region = sec::TestPkiRegion{48.137154, 11.576124, 2000};
    sec::CreateTestPki(o);
    for (const char* c : {"root", "aa", "at"})
      Put("certificate", std::string(c) + "_" + std::to_string(with_region),
          sec::LoadCertificateFile(o.out_dir + "/" + c + ".cert").encoding);
    auto cred = std::make_shared<const sec::Credentials>(
        sec::Credentials::Load(sec::SecurityFilesInDir(o.out_dir), t0 + 1000000));
    sec::Its1609Signer signer(cred, {520.0, 1000000, true});
    GnConfig gn;
    GnPositionVector pv{481371540, 115761240, true, 0, 0};
    const std::vector<std::pair<PacketSigner::Message, uint16_t>> kinds = {
        {PacketSigner::Message::kCam, kBtpPortCam},
        {PacketSigner::Message::kDenm, kBtpPortDenm},
        {PacketSigner::Message::kCpm, kBtpPortCpm}};
    for (int i = 0; i < 2; ++i) {
      for (const auto& [m, port] : kinds) {
        const std::vector<uint8_t> plain =
            BuildShbBtpB(gn, pv, 1000, port, std::vector<uint8_t>(20 + 30 * i, 0x5A), 2, 1000);
        const std::vector<uint8_t> s = signer.Secure(m, t0 + 1000000 + i * 100000, plain);
        Put("secured_data", "packet_" + std::to_string(n++), s);
        Put("secured_data", "data_" + std::to_string(n++),
            std::vector<uint8_t>(s.begin() + 4, s.end()));
      }
    }
  }
  return 0;
}
