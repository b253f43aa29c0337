// Signed V2X against implementations nobody here wrote, through the fixed command lines:
// `p2cws pki init`, then `p2cws scenarios --pcap --security` on the scenario bench;
//   * Wireshark 4.0 (tshark) dissects every packet as GeoNetworking secured -> IEEE 1609.2
//     signedData -> BTP -> DENM / CPM, with no malformed or expert-flagged field, psid 37 / 639,
//     generationTime of the run and the DENMs' generation location;
//   * python3-cryptography (verify_1609_pcap.py, tshark's dissection) verifies every signature
//     against at.cert's key; one bit changed in one message makes exactly that one fail;
//   * our own verifier (SecuredReceiver) accepts every packet with the trust list;
//   * bad credentials end the command with exit status 2 and a message naming the file.
// Without tshark / python3-cryptography / the binary the test skips, unless P2CWS_REQUIRE_DATA=1.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/test_paths.h"
#include "common/tshark.h"
#include "core/paths.h"
#include "mapem_samples.h"
#include "v2x/geonet.h"
#include "v2x/mapem.h"
#include "v2x/pcap.h"
#include "v2x/security/ieee1609.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"

namespace p2cws::v2x::sec {
namespace {

using p2cws::testing::RunCommand;
using p2cws::testing::TsharkFields;

std::string Dir(const std::string& name) {
  std::string d = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out/interop_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

int Exit(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

bool HavePythonCryptography() { return Exit("python3 -c 'import cryptography' 2>/dev/null") == 0; }

#define REQUIRE_TOOLS()                                                                   \
  P2CWS_REQUIRE_BINARY();                                                                 \
  P2CWS_REQUIRE_TSHARK();                                                                 \
  P2CWS_REQUIRE_OR_SKIP_(!HavePythonCryptography(), "python3-cryptography not installed", \
                         "scripts/setup.sh installs the Debian package")

const std::string kVerifier = std::string(P2CWS_SOURCE_DIR) + "/tests/v2x/verify_1609_pcap.py";

// pki init + scenarios --security: the signed pcap.
std::string SignedScenarioPcap(const std::string& dir) {
  const std::string bin = p2cws::testing::BinaryPath();
  EXPECT_EQ(Exit(bin + " pki init --out " + dir + "/pki --valid-days 7 > " + dir + "/pki.txt"), 0);
  // Two scenarios of the bench (~500 packets: tshark's JSON of the whole bench takes 30 s).
  const std::string scen = dir + "/scenarios";
  std::filesystem::create_directories(scen);
  for (const char* f : {"cpfa50_40kmh.yaml", "diagonal_jaywalker_50kmh.yaml"})
    std::filesystem::copy_file(std::string(P2CWS_SOURCE_DIR) + "/tests/scenarios/" + f,
                               scen + "/" + f);
  std::string pcap = dir + "/signed.pcap";
  const int rc = Exit(bin + " scenarios --dir " + scen + " --pcap " + pcap + " --security " + dir +
                      "/pki > /dev/null 2> " + dir + "/err.txt");
  EXPECT_TRUE(rc == 0 || rc == 1) << rc;  // 1: a scenario's verdict, not an error
  return pcap;
}

TEST(SecurityInterop, TsharkDissectsSignedDenmAndCpm) {
  REQUIRE_TOOLS();
  const std::string d = Dir("tshark");
  const std::string pcap = SignedScenarioPcap(d);
  const int64_t now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  const auto rows = TsharkFields(
      pcap, {"geonw.bh.nh", "ieee1609dot2.protocolVersion", "ieee1609dot2.psid",
             "ieee1609dot2.generationTime", "ieee1609dot2.latitude", "ieee1609dot2.signer",
             "btpb.dstport", "its.messageID", "_ws.malformed", "_ws.expert.message"});
  ASSERT_GT(rows.size(), 50u);
  // The first occurrence: headerInfo comes before the signer's certificate (whose
  // appPermissions list psids too).
  auto first = [](const std::string& v) { return v.substr(0, v.find(',')); };
  std::set<std::string> psids, signers;
  int denms = 0, cpms = 0;
  int64_t first_gen = INT64_MAX, last_gen = 0;
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("_ws.malformed"), "");
    // The one expert item: a Note packet-geonw.c raises for every secured packet whose basic
    // header RHL is < 5 (it cannot see the SHB header type there; SHB requires RHL 1).
    EXPECT_EQ(r.at("_ws.expert.message"), "\"Remain Hop Limit\" only 1");
    EXPECT_EQ(r.at("geonw.bh.nh"), "2");  // secured packet
    EXPECT_EQ(first(r.at("ieee1609dot2.protocolVersion")), "3");
    const std::string psid = first(r.at("ieee1609dot2.psid"));
    psids.insert(psid);
    signers.insert(r.at("btpb.dstport") + ":" + r.at("ieee1609dot2.signer"));
    const int64_t gen = std::stoll(r.at("ieee1609dot2.generationTime"));
    first_gen = std::min(first_gen, gen);
    last_gen = std::max(last_gen, gen);
    if (r.at("btpb.dstport") == "2002") {
      ++denms;
      EXPECT_EQ(psid, "37");
      EXPECT_EQ(r.at("its.messageID"), "1");
      // Generation location: the RSU, the scenarios' origin 48.137154 N.
      EXPECT_EQ(r.at("ieee1609dot2.latitude"), "481371540");
    } else {
      ++cpms;
      EXPECT_EQ(r.at("btpb.dstport"), "2009");
      EXPECT_EQ(psid, "639");
      EXPECT_EQ(r.at("ieee1609dot2.latitude"), "");
    }
  }
  EXPECT_GT(denms, 0);
  EXPECT_GT(cpms, 0);
  EXPECT_EQ(psids, (std::set<std::string>{"37", "639"}));
  // SignerIdentifier: DENM certificate (1) only; CPM digest (0) and certificate (1).
  EXPECT_EQ(signers, (std::set<std::string>{"2002:1", "2009:0", "2009:1"}));
  // Stamped from the moment of the run: TAI µs since 2004 within minutes of now.
  const int64_t now_time64 = Time64FromUtcUs(now_us);
  EXPECT_LT(std::llabs(first_gen - now_time64), 600000000LL);
  EXPECT_GT(last_gen, first_gen);
}

TEST(SecurityInterop, PythonCryptographyVerifiesEverySignatureAndCatchesOneBit) {
  REQUIRE_TOOLS();
  const std::string d = Dir("python");
  const std::string pcap = SignedScenarioPcap(d);
  const std::string at = d + "/pki/at.cert";
  const std::string out = RunCommand("python3 " + kVerifier + " " + pcap + " " + at + " 2>&1");
  const std::vector<PcapRecord> records = ReadPcap(pcap);
  const std::string n = std::to_string(records.size());
  EXPECT_NE(out.find("verified " + n + " of " + n + ","), std::string::npos)
      << out.substr(out.size() > 400 ? out.size() - 400 : 0);
  EXPECT_EQ(out.find("BAD"), std::string::npos);
  EXPECT_EQ(Exit("python3 " + kVerifier + " " + pcap + " " + at + " > /dev/null"), 0);

  // One bit of one message: the SHB latitude inside the signed unsecuredData of record 5.
  std::vector<PcapRecord> changed = records;
  std::vector<uint8_t>& f = changed[4].frame;
  size_t at_len = 14 + 4 + 3 + 1 + 2;  // Ethernet, basic header, 03 81 00, 40, 03 80
  const size_t len_octets = (f[at_len] & 0x80) ? 1 + (f[at_len] & 0x7F) : 1;
  const size_t shb_lat = at_len + len_octets + 8 + 8 + 4;
  f[shb_lat + 3] ^= 0x01;
  const std::string bad_pcap = d + "/one_bit.pcap";
  {
    PcapWriter w(bad_pcap);
    for (const auto& r : changed) w.Write(r.utc_us, r.frame);
  }
  const std::string bad = RunCommand("python3 " + kVerifier + " " + bad_pcap + " " + at);
  EXPECT_NE(bad.find("BAD 5 signature"), std::string::npos) << bad;
  const std::string m = std::to_string(records.size() - 1);
  EXPECT_NE(bad.find("verified " + m + " of " + n + ","), std::string::npos);
  EXPECT_EQ(Exit("python3 " + kVerifier + " " + bad_pcap + " " + at + " > /dev/null"), 1);

  // Our verifier with the trust list agrees on both files.
  const SecurityFiles files = SecurityFilesInDir(d + "/pki");
  std::vector<Certificate> trust;
  for (const auto& t : files.trust) trust.push_back(LoadCertificateFile(t));
  SecuredReceiver rx(trust, {});
  int rejected = 0;
  for (size_t i = 0; i < changed.size(); ++i) {
    const std::vector<PcapRecord>* both[] = {&records, &changed};
    for (const std::vector<PcapRecord>* set : both) {
      const auto& fr = (*set)[i].frame;
      const auto r = rx.Receive(fr.data() + 14, fr.size() - 14, (*set)[i].utc_us);
      if (r.reject != SecurityReject::kNone) {
        ++rejected;
        EXPECT_EQ(set, both[1]);
        EXPECT_EQ(i, 4u);
        EXPECT_EQ(r.reject, SecurityReject::kBadSignature) << r.detail;
      }
    }
  }
  EXPECT_EQ(rejected, 1);
}

// `p2cws run --pcap --security` on the demo video (the golden replay's site and OBU car, whose
// first 120 frames hold conflicts): every DENM and CPM is signed (psid 37 / 639, DENMs with the
// certificate), python3-cryptography verifies all of them against at.cert, and so does ours.
TEST(SecurityInterop, RunSignsEveryDenmAndCpmOfTheVideo) {
  REQUIRE_TOOLS();
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("centernet.onnx"));
  const std::string d = Dir("run");
  const std::string bin = p2cws::testing::BinaryPath();
  const std::string src = P2CWS_SOURCE_DIR;
  ASSERT_EQ(Exit(bin + " pki init --out " + d + "/pki > /dev/null"), 0);
  const std::string pcap = d + "/run.pcap";
  ASSERT_EQ(Exit(bin + " run --site " + src + "/sites/vtest.yaml --vehicle-reports " + src +
                 "/sites/vtest-obu.jsonl --pcap " + pcap + " --security " + d +
                 "/pki --max-frames 120 --no-video --out " + d + "/out > " + d + "/run.txt 2>&1"),
            0);
  std::ifstream sf(d + "/out/summary.json");
  const nlohmann::json v = nlohmann::json::parse(sf).at("v2x");
  EXPECT_EQ(v.at("sign_failures"), 0) << v.dump();
  EXPECT_EQ(v.at("cpm_sent"), 120) << v.dump();  // one per frame at the video's 10 Hz
  EXPECT_GT(v.at("denm_sent").get<int>(), 0) << v.dump();
  EXPECT_EQ(v.at("signed").get<int>(), v.at("cpm_sent").get<int>() + v.at("denm_sent").get<int>())
      << v.dump();
  EXPECT_EQ(v.at("security").get<std::string>().rfind("signed (AT ", 0), 0u) << v.dump();

  const std::vector<PcapRecord> records = ReadPcap(pcap);
  ASSERT_EQ(static_cast<int>(records.size()), v.at("signed").get<int>());
  const std::string n = std::to_string(records.size());
  const std::string out =
      RunCommand("python3 " + kVerifier + " " + pcap + " " + d + "/pki/at.cert 2>&1");
  EXPECT_NE(out.find("verified " + n + " of " + n + ","), std::string::npos)
      << out.substr(out.size() > 400 ? out.size() - 400 : 0);
  std::map<std::string, int> per_port;  // BTP port : psid : signer kind
  auto first = [](const std::string& s) { return s.substr(0, s.find(',')); };
  for (const auto& r : TsharkFields(
           pcap, {"btpb.dstport", "ieee1609dot2.psid", "ieee1609dot2.signer", "_ws.malformed"})) {
    EXPECT_EQ(r.at("_ws.malformed"), "");
    ++per_port[r.at("btpb.dstport") + ":" + first(r.at("ieee1609dot2.psid")) + ":" +
               r.at("ieee1609dot2.signer")];
  }
  EXPECT_EQ(per_port["2002:37:1"], v.at("denm_sent").get<int>());  // DENM: the certificate
  EXPECT_EQ(per_port["2009:639:0"] + per_port["2009:639:1"], 120);
  EXPECT_GE(per_port["2009:639:1"], 12);  // the certificate at least once per second (12 s)
  const SecurityFiles files = SecurityFilesInDir(d + "/pki");
  std::vector<Certificate> trust;
  for (const auto& t : files.trust) trust.push_back(LoadCertificateFile(t));
  SecuredReceiver rx(trust, {});
  for (const PcapRecord& r : records) {
    const auto res = rx.Receive(r.frame.data() + 14, r.frame.size() - 14, r.utc_us);
    EXPECT_EQ(res.reject, SecurityReject::kNone) << res.detail;
  }
}

// A traffic-light controller's AT (`pki init --its-aids 137,138`) signs MAPEM / SPATEM: tshark
// dissects them as secured MAPEM / SPATEM with psid 138 / 137, and python3-cryptography verifies
// both against that AT.
TEST(SecurityInterop, SignedMapemAndSpatemDissectAndVerify) {
  REQUIRE_TOOLS();
  const std::string d = Dir("tlc");
  const std::string bin = p2cws::testing::BinaryPath();
  ASSERT_EQ(Exit(bin + " pki init --out " + d + "/pki --its-aids 137,138 > /dev/null"), 0);
  const Certificate at = LoadCertificateFile(d + "/pki/at.cert");
  EXPECT_NE(at.Permission(kPsidSpatem), nullptr);
  EXPECT_NE(at.Permission(kPsidMapem), nullptr);
  EXPECT_EQ(at.Permission(kPsidCam), nullptr);
  EXPECT_EQ(at.Permission(kPsidDenm), nullptr);
  const int64_t now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  auto cred = std::make_shared<const Credentials>(
      Credentials::Load(SecurityFilesInDir(d + "/pki"), now_us, {kPsidSpatem, kPsidMapem}));
  Its1609Signer signer(cred, {});
  GnConfig gn;
  GnPositionVector pv;
  pv.latitude = 481371540;
  pv.longitude = 115761240;
  const std::string pcap = d + "/tlc.pcap";
  {
    PcapWriter w(pcap);
    const auto framed = [&](uint16_t port, const std::vector<uint8_t>& pdu) {
      return BuildShbBtpB(gn, pv, 0, port, pdu, kTrafficClassMapSpat, 1000);
    };
    w.Write(now_us,
            WrapEthernet(
                gn, signer.Secure(PacketSigner::Message::kMapem, now_us,
                                  framed(kBtpPortMapem,
                                         EncodeMapem(v2x::testing::SampleIntersectionMapem())))));
    w.Write(now_us + 100000,
            WrapEthernet(gn, signer.Secure(PacketSigner::Message::kSpatem, now_us + 100000,
                                           framed(kBtpPortSpatem,
                                                  EncodeSpatem(v2x::testing::SampleSpatem())))));
  }
  const auto rows = TsharkFields(
      pcap, {"geonw.bh.nh", "ieee1609dot2.psid", "btpb.dstport", "its.messageID", "_ws.malformed"});
  ASSERT_EQ(rows.size(), 2u);
  auto first = [](const std::string& s) { return s.substr(0, s.find(',')); };
  EXPECT_EQ(rows[0].at("geonw.bh.nh"), "2");
  EXPECT_EQ(first(rows[0].at("ieee1609dot2.psid")), "138");
  EXPECT_EQ(rows[0].at("its.messageID"), "5");  // MAPEM
  EXPECT_EQ(first(rows[1].at("ieee1609dot2.psid")), "137");
  EXPECT_EQ(rows[1].at("its.messageID"), "4");  // SPATEM
  for (const auto& r : rows) EXPECT_EQ(r.at("_ws.malformed"), "");
  const std::string out =
      RunCommand("python3 " + kVerifier + " " + pcap + " " + d + "/pki/at.cert 2>&1");
  EXPECT_NE(out.find("verified 2 of 2,"), std::string::npos) << out;
  // --its-aids takes only the five ITS-AIDs this unit knows.
  EXPECT_EQ(Exit(bin + " pki init --out " + d + "/p3 --its-aids 36,40 > /dev/null 2>&1"), 2);
}

TEST(SecurityInterop, BadCredentialsExitTwoNamingTheFile) {
  P2CWS_REQUIRE_BINARY();
  const std::string d = Dir("bad");
  const std::string bin = p2cws::testing::BinaryPath();
  ASSERT_EQ(Exit(bin + " pki init --out " + d + "/pki > /dev/null"), 0);
  const std::string scen = bin + " scenarios --dir " + P2CWS_SOURCE_DIR +
                           "/tests/scenarios --pcap " + d + "/x.pcap --security " + d + "/pki";
  ::chmod((d + "/pki/at.key").c_str(), 0644);
  EXPECT_EQ(Exit(scen + " > /dev/null 2> " + d + "/err1.txt"), 2);
  std::ifstream e1(d + "/err1.txt");
  const std::string err1((std::istreambuf_iterator<char>(e1)), std::istreambuf_iterator<char>());
  EXPECT_NE(err1.find(d + "/pki/at.key"), std::string::npos) << err1;
  EXPECT_NE(err1.find("accessible to other users"), std::string::npos) << err1;
  EXPECT_EQ(err1.find("BEGIN PRIVATE KEY"), std::string::npos);  // never the key itself
  ::chmod((d + "/pki/at.key").c_str(), 0600);
  std::filesystem::copy_file(d + "/pki/at.key", d + "/pki/at.cert",
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(Exit(scen + " > /dev/null 2> " + d + "/err2.txt"), 2);
  std::ifstream e2(d + "/err2.txt");
  const std::string err2((std::istreambuf_iterator<char>(e2)), std::istreambuf_iterator<char>());
  EXPECT_NE(err2.find(d + "/pki/at.cert: not a COER"), std::string::npos) << err2;
  EXPECT_EQ(Exit(bin + " pki init --out " + d + "/p2 --region 48.1,11.5 > /dev/null 2>&1"), 2);
}

}  // namespace
}  // namespace p2cws::v2x::sec
