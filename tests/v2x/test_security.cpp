// IEEE 1609.2 / ETSI TS 103 097 security (v2x/security): COER known answers derived by hand from
// X.696 and the 1609.2 ASN.1 (the derivation beside each byte string), ECDSA P-256 against the
// RFC 6979 A.2.5 test vector, the test PKI, start-up errors naming the file, and every reason the
// verifier of received packets refuses one for.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "v2x/geonet.h"
#include "v2x/security/coer.h"
#include "v2x/security/crypto.h"
#include "v2x/security/ieee1609.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"

namespace p2cws::v2x::sec {
namespace {

Bytes FromHex(const std::string& hex) {
  Bytes out;
  std::string h;
  for (char c : hex)
    if (c != ' ') h.push_back(c);
  for (size_t i = 0; i + 1 < h.size(); i += 2)
    out.push_back(static_cast<uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return out;
}
std::string ToHex(const Bytes& b) { return Hex(b.data(), b.size()); }

// 2026-06-01T00:00:00Z: inside every certificate the tests make (validity starts 2026-05-31).
constexpr int64_t kNowUs = 1780272000000000;
constexpr int64_t kPkiStartUs = kNowUs - 86400000000LL;

// --- COER (X.696) ---------------------------------------------------------------------------

TEST(Coer, LengthDeterminants) {
  // § 8.6: < 128 in one octet; else 0x80 | number of octets, then the minimal octets.
  const std::vector<std::pair<size_t, std::string>> cases = {
      {0, "00"}, {127, "7f"}, {128, "8180"}, {255, "81ff"}, {256, "820100"}, {65536, "83010000"}};
  for (const auto& [n, hex] : cases) {
    CoerWriter w;
    w.Length(n);
    EXPECT_EQ(ToHex(w.bytes()), hex) << n;
    CoerReader r(w.bytes());
    EXPECT_EQ(r.Length("len"), n);
    r.ExpectEnd("len");
  }
}

TEST(Coer, IntegersAreMinimal) {
  // Psid (INTEGER (0..MAX)): length + minimal unsigned octets; 639 = 0x027F.
  const std::vector<std::pair<uint64_t, std::string>> u = {
      {0, "0100"}, {36, "0124"}, {37, "0125"}, {255, "01ff"}, {256, "020100"}, {639, "02027f"}};
  for (const auto& [v, hex] : u) {
    CoerWriter w;
    w.UnsignedInteger(v);
    EXPECT_EQ(ToHex(w.bytes()), hex) << v;
    CoerReader r(w.bytes());
    EXPECT_EQ(r.UnsignedInteger("u"), v);
  }
  // Unconstrained INTEGER: minimal two's complement.
  const std::vector<std::pair<int64_t, std::string>> s = {
      {0, "0100"},  {2, "0102"},    {127, "017f"},   {128, "020080"},
      {-1, "01ff"}, {-128, "0180"}, {-129, "02ff7f"}};
  for (const auto& [v, hex] : s) {
    CoerWriter w;
    w.SignedInteger(v);
    EXPECT_EQ(ToHex(w.bytes()), hex) << v;
    CoerReader r(w.bytes());
    EXPECT_EQ(r.SignedInteger("s"), v);
  }
}

TEST(Coer, PreambleTagsAndEnumerated) {
  CoerWriter w;
  w.Preamble({true, false, true});  // 101 + 5 zero padding bits
  w.Preamble({false, true, false, false, false, false, false, false, true});  // 9 bits: 2 octets
  w.Tag(0);                                                                   // [0] -> 10 000000
  w.Tag(3);
  w.Enumerated(0);
  EXPECT_EQ(ToHex(w.bytes()),
            "a0"
            "4080"
            "80"
            "83"
            "00");
  CoerReader r(w.bytes());
  EXPECT_EQ(r.Preamble(3, "p"), 5u);
}

TEST(Coer, ReaderRefusesNonCanonicalAndTruncatedInput) {
  auto throws = [](const std::string& hex, auto fn) {
    const Bytes b = FromHex(hex);
    CoerReader r(b);
    EXPECT_THROW(fn(r), CoerError) << hex;
  };
  throws("8105", [](CoerReader& r) { r.Length("l"); });             // long form for 5
  throws("820080", [](CoerReader& r) { r.Length("l"); });           // leading zero octet
  throws("020024", [](CoerReader& r) { r.UnsignedInteger("u"); });  // leading zero
  throws("020005", [](CoerReader& r) { r.SignedInteger("s"); });    // redundant sign octet
  throws("02ff80", [](CoerReader& r) { r.SignedInteger("s"); });
  throws("21", [](CoerReader& r) { r.Preamble(3, "p"); });      // padding bit set
  throws("41", [](CoerReader& r) { r.Tag("t"); });              // application class
  throws("0a0102", [](CoerReader& r) { r.OctetString("o"); });  // 10 announced, 2 there
  throws("0102", [](CoerReader& r) {                            // one octet left over
    r.U8("a");
    r.ExpectEnd("x");
  });
}

TEST(Coer, SkipsExtensionAdditions) {
  // Presence bitmap: length 2, 7 unused bits, bit 0 set; then one open type of 3 octets.
  const Bytes b = FromHex("020780 03aabbcc 55");
  CoerReader r(b);
  r.SkipExtensions("ext");
  EXPECT_EQ(r.U8("after"), 0x55);
  r.ExpectEnd("x");
}

// --- 1609.2 structures ----------------------------------------------------------------------

Certificate SampleCertificate() {
  Certificate c;
  c.issuer_digest = {1, 2, 3, 4, 5, 6, 7, 8};
  c.start_time32 = 0x12345678;
  c.duration_choice = 4;  // hours
  c.duration_value = 168;
  GeographicRegion g;
  g.center = {481371540, 115761240};
  g.radius_m = 1000;
  c.region = g;
  PsidSsp p;
  p.psid = kPsidCam;
  p.has_ssp = true;
  p.ssp = {0x01, 0x00, 0x00};
  c.app_permissions = {p};
  c.verification_key.form = 2;
  c.verification_key.x.fill(0x11);
  c.has_signature = true;
  c.signature.r.form = 0;
  c.signature.r.x.fill(0x22);
  c.signature.s.fill(0x33);
  return c;
}

TEST(Ieee1609, CertificateKnownAnswer) {
  const std::string expected =
      "80"  // CertificateBase preamble: signature present
      "03"  // version 3
      "00"  // type explicit
      "80"
      "0102030405060708"  // issuer sha256AndDigest
      "50"                // ToBeSignedCertificate: ext 0, region 1, assurance 0, app 1, 0 0 0 0
      "83"                // id: none ([3] NULL)
      "000000"
      "0000"  // cracaId, crlSeries
      "12345678"
      "84"
      "00a8"  // validityPeriod: start, hours (168)
      "80"
      "1cb12594"
      "06e66058"
      "03e8"  // circularRegion: 48.137154, 11.576124, 1000 m
      "0101"  // SequenceOfPsidSsp: quantity 1
      "80"
      "0124"  //   PsidSsp: ssp present, psid 36
      "81"
      "04"
      "03010000"  //   bitmapSsp (extension alternative: open type of 4 octets)
      "80"
      "80"
      "82" +
      std::string(64, '1') +  // verificationKey ecdsaNistP256 compressed-y-0
      "80"
      "80" +
      std::string(64, '2') + std::string(64, '3');  // signature: P-256, x-only r, s
  Certificate c = SampleCertificate();
  const Bytes enc = EncodeCertificate(c);
  EXPECT_EQ(ToHex(enc), expected);
  const Certificate back = ParseCertificate(enc);
  EXPECT_EQ(back.encoding, enc);
  EXPECT_EQ(back.issuer_digest, c.issuer_digest);
  EXPECT_EQ(back.start_time32, 0x12345678u);
  EXPECT_EQ(back.DurationSeconds(), 168 * 3600);
  ASSERT_TRUE(back.region);
  EXPECT_EQ(back.region->radius_m, 1000);
  ASSERT_EQ(back.app_permissions.size(), 1u);
  EXPECT_EQ(back.app_permissions[0].ssp, (Bytes{1, 0, 0}));
  EXPECT_EQ(back.verification_key.x, c.verification_key.x);
  // The tbs octets are the slice between the issuer and the signature.
  EXPECT_EQ(ToHex(back.tbs_encoding), ToHex(EncodeToBeSignedCertificate(c)));
  EXPECT_EQ(back.tbs_encoding.size(), enc.size() - 12 - 66);
}

TEST(Ieee1609, CertificateWithAnExtensionAdditionParses) {
  // A 1609.2-2022 certificate: ToBeSignedCertificate's extension bit set and the first
  // addition (flags, BIT STRING SIZE(8)) present after verifyKeyIndicator: presence bitmap
  // 02 07 80 (2 octets, 7 unused bits, bit 0 set), then the addition as an open type 01 80.
  const Bytes plain = EncodeCertificate(SampleCertificate());
  Bytes ext = plain;
  ext[12] |= 0x80;  // tbs preamble (after 80 03 00 80 + 8-octet digest)
  const Bytes addition = FromHex(
      "020780"
      "0180");
  ext.insert(ext.end() - 66, addition.begin(), addition.end());
  const Certificate c = ParseCertificate(ext);
  EXPECT_EQ(c.encoding, ext);
  EXPECT_EQ(c.tbs_encoding.size(), ext.size() - 12 - 66);
  EXPECT_EQ(c.app_permissions.size(), 1u);
  EXPECT_EQ(c.signature.s[0], 0x33);
  // Extension bit set but no bitmap: truncated.
  Bytes bad = plain;
  bad[12] |= 0x80;
  EXPECT_THROW(ParseCertificate(bad), CoerError);
}

TEST(Ieee1609, SignedDataKnownAnswer) {
  SignedDataHeader h;
  h.psid = kPsidCpm;
  h.generation_time = 0x0102030405060708ULL;
  const Bytes tbs = EncodeToBeSignedData({0xDE, 0xAD}, h);
  EXPECT_EQ(ToHex(tbs),
            "40"  // SignedDataPayload: ext 0, data present, extDataHash absent
            "03"
            "80"
            "02dead"              // Ieee1609Dot2Data: version 3, unsecuredData, 2 octets
            "40"                  // HeaderInfo: ext 0, generationTime present, the 5 others absent
            "02027f"              // psid 639
            "0102030405060708");  // generationTime (Time64)
  SignedDataHeader d;
  d.psid = kPsidDenm;
  d.generation_time = 1;
  d.generation_location = SignedDataHeader::Location{-1, 2, 0xF000};
  EXPECT_EQ(ToHex(EncodeToBeSignedData({}, d)),
            "40"
            "038000"
            "50"
            "0125"
            "0000000000000001"
            "ffffffff"
            "00000002"
            "f000");

  EcdsaP256Signature sig;
  sig.r.form = 0;
  sig.r.x.fill(0xAB);
  sig.s.fill(0xCD);
  const HashedId8 digest = {9, 8, 7, 6, 5, 4, 3, 2};
  const Bytes data = EncodeSignedData(tbs, SignedData::Signer::kDigest, digest, {}, sig);
  std::string ab, cd;
  for (int i = 0; i < 32; ++i) {
    ab += "ab";
    cd += "cd";
  }
  EXPECT_EQ(ToHex(data),
            "03"  // protocolVersion 3
            "81"  // Ieee1609Dot2Content: signedData [1]
            "00"  // hashId sha256
                + ToHex(tbs) +
                "80"
                "0908070605040302"  // signer: digest [0] HashedId8
                "80"
                "80" +
                ab + cd);  // ecdsaNistP256Signature, x-only r, s
  const SignedData back = ParseSignedData(data.data(), data.size());
  EXPECT_EQ(back.payload, (Bytes{0xDE, 0xAD}));
  EXPECT_EQ(back.header.psid, kPsidCpm);
  EXPECT_EQ(*back.header.generation_time, 0x0102030405060708ULL);
  EXPECT_EQ(back.signer, SignedData::Signer::kDigest);
  EXPECT_EQ(back.signer_digest, digest);
  EXPECT_EQ(back.signature.s, sig.s);
  EXPECT_EQ(back.tbs_encoding, tbs);
}

TEST(Ieee1609, TimesAndElevation) {
  // 2020-01-01T00:00:00Z: TimestampIts 504921605000 ms (its_time.h), so Time64 in µs.
  EXPECT_EQ(Time64FromUtcUs(1577836800000000 + 123), 504921605000000 + 123);
  EXPECT_EQ(Time32FromUtcUs(1577836800000000), 504921605u);
  EXPECT_EQ(UtcUsFromTime64(504921605000123), 1577836800000123);
  EXPECT_EQ(ElevationFromMetres(520.0), 5200);
  EXPECT_EQ(ElevationFromMetres(-0.1), 0xFFFF);
  EXPECT_EQ(ElevationFromMetres(1e9), 0xEFFF);
}

TEST(Ieee1609, RegionContains) {
  GeographicRegion g;
  g.center = {481371540, 115761240};
  g.radius_m = 1000;
  // 0.008 deg of latitude = 889.6 m (inside), 0.0095 deg = 1056 m (outside).
  EXPECT_TRUE(RegionContains(g, {481371540 + 80000, 115761240}));
  EXPECT_FALSE(RegionContains(g, {481371540 + 95000, 115761240}));
}

// --- ECDSA ----------------------------------------------------------------------------------

TEST(Crypto, VerifiesTheRfc6979P256Sha256Vector) {
  // RFC 6979 A.2.5, P-256, SHA-256, message "sample".
  EccP256Point key;
  key.form = 4;
  const Bytes x = FromHex("60FED4BA255A9D31C961EB74C6356D68C049B8923B61FA6CE669622E60F29FB6");
  const Bytes y = FromHex("7903FE1008B8BC99A41AE9E95628BC64F2F1B20C2D7E9F5177A3C294D4462299");
  std::copy(x.begin(), x.end(), key.x.begin());
  std::copy(y.begin(), y.end(), key.y.begin());
  EcdsaP256Signature sig;
  const Bytes r = FromHex("EFD48B2AACB6A8FD1140DD9CD45E81D69D2C877B56AAF991C34D0EA84EAF3716");
  const Bytes s = FromHex("F7CB1C942D657C41D436C7A1B6E29F65F3E900DBB9AFF4064DC4AB2F843ACDA8");
  sig.r.form = 0;
  std::copy(r.begin(), r.end(), sig.r.x.begin());
  std::copy(s.begin(), s.end(), sig.s.begin());
  const Bytes msg = {'s', 'a', 'm', 'p', 'l', 'e'};
  EXPECT_TRUE(VerifyP256(key, msg, sig));
  EccP256Point compressed = key;
  compressed.form = 3;  // y is odd (…99)
  EXPECT_TRUE(VerifyP256(compressed, msg, sig));
  compressed.form = 2;  // the other point with this x
  EXPECT_FALSE(VerifyP256(compressed, msg, sig));
  EcdsaP256Signature bad = sig;
  bad.s[31] ^= 1;
  EXPECT_FALSE(VerifyP256(key, msg, bad));
  EXPECT_FALSE(VerifyP256(key, {'s', 'a', 'm', 'p', 'l', 'f'}, sig));
}

TEST(Crypto, HashedId8IsTheLowOrderEightOctets) {
  // SHA-256("sample") = af2bdbe1...8a62add1bf.
  EXPECT_EQ(Hex(HashedId8Of({'s', 'a', 'm', 'p', 'l', 'e'})), "62113d8a62add1bf");
}

TEST(Crypto, SignatureInputIsHashOfTbsThenHashOfSigner) {
  const Bytes in = SignatureInput({'s', 'a', 'm', 'p', 'l', 'e'}, nullptr);
  EXPECT_EQ(ToHex(in),
            "af2bdbe1aa9b6ec1e2ade1d694f41fc71a831d0268e9891562113d8a62add1bf"
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");  // SHA-256("")
}

// --- test PKI and credentials ----------------------------------------------------------------

std::string TempDir(const std::string& name) {
  std::string d = std::string(P2CWS_BINARY_DIR) + "/tests/v2x/out/sec_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

TestPkiResult MakePki(const std::string& dir, std::optional<TestPkiRegion> region = {}) {
  TestPkiOptions o;
  o.out_dir = dir;
  o.valid_days = 30;
  o.region = region;
  o.now_utc_us = kPkiStartUs;
  return CreateTestPki(o);
}

TEST(Pki, InitWritesAChainThatLoads) {
  const std::string d = TempDir("init");
  const TestPkiResult r = MakePki(d);
  for (const char* f : {"root.key", "aa.key", "at.key"}) {
    struct stat st {};
    ASSERT_EQ(::stat((d + "/" + f).c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u) << f;
  }
  const Certificate root = LoadCertificateFile(d + "/root.cert");
  const Certificate aa = LoadCertificateFile(d + "/aa.cert");
  const Certificate at = LoadCertificateFile(d + "/at.cert");
  EXPECT_TRUE(root.issuer_self);
  EXPECT_EQ(aa.issuer_digest, r.root_id);
  EXPECT_EQ(at.issuer_digest, r.aa_id);
  EXPECT_FALSE(at.name);  // AT id: none
  EXPECT_TRUE(at.Permission(36) && at.Permission(37) && at.Permission(639));
  EXPECT_EQ(at.DurationSeconds(), 30 * 86400);
  EXPECT_EQ(at.start_time32, Time32FromUtcUs(kPkiStartUs));
  const Credentials c = Credentials::Load(SecurityFilesInDir(d), kNowUs);
  EXPECT_EQ(c.at_id, r.at_id);
  // The AA's and the AT's signatures verify with the issuer keys (H(tbs) || H(issuer)).
  EXPECT_TRUE(VerifyP256(root.verification_key, SignatureInput(aa.tbs_encoding, &root.encoding),
                         aa.signature));
  EXPECT_TRUE(
      VerifyP256(aa.verification_key, SignatureInput(at.tbs_encoding, &aa.encoding), at.signature));
  EXPECT_TRUE(VerifyP256(root.verification_key, SignatureInput(root.tbs_encoding, nullptr),
                         root.signature));
}

void ExpectLoadError(const SecurityFiles& f, int64_t now, const std::string& file,
                     const std::string& what) {
  try {
    Credentials::Load(f, now);
    ADD_FAILURE() << "no error, expected " << what;
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST(Pki, StartUpErrorsNameTheFile) {
  const std::string d = TempDir("errors");
  MakePki(d);
  const SecurityFiles ok = SecurityFilesInDir(d);
  // Not COER: a PEM key where the certificate should be.
  SecurityFiles f = ok;
  f.certificate = d + "/at.key";
  ExpectLoadError(f, kNowUs, d + "/at.key", "not a COER");
  // A key of another certificate.
  f = ok;
  f.key = d + "/aa.key";
  ExpectLoadError(f, kNowUs, d + "/aa.key", "does not match the certificate");
  // Expired (30 days from kPkiStartUs) and not yet valid.
  ExpectLoadError(ok, kPkiStartUs + 31 * 86400000000LL, d + "/at.cert", "expired");
  ExpectLoadError(ok, kPkiStartUs - 86400000000LL, d + "/at.cert", "not valid yet");
  // Trust list without the issuer (the AA), or without the AA's root.
  f = ok;
  f.trust = {d + "/root.cert"};
  ExpectLoadError(f, kNowUs, d + "/at.cert", "is not in the trust list");
  f.trust = {d + "/aa.cert"};
  ExpectLoadError(f, kNowUs, d + "/aa.cert", "is not in the trust list");
  // World-readable key.
  ::chmod(ok.key.c_str(), 0644);
  ExpectLoadError(ok, kNowUs, ok.key, "accessible to other users");
  ::chmod(ok.key.c_str(), 0600);
  EXPECT_NO_THROW(Credentials::Load(ok, kNowUs));
  // A truncated certificate.
  std::ifstream in(ok.certificate, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(d + "/short.cert", std::ios::binary) << bytes.substr(0, bytes.size() - 5);
  f = ok;
  f.certificate = d + "/short.cert";
  ExpectLoadError(f, kNowUs, d + "/short.cert", "truncated");
}

TEST(Pki, RegionOption) {
  const TestPkiRegion r = ParseTestPkiRegion("48.137154,11.576124,1000");
  EXPECT_DOUBLE_EQ(r.lat_deg, 48.137154);
  EXPECT_DOUBLE_EQ(r.radius_m, 1000);
  EXPECT_THROW(ParseTestPkiRegion("48.1,11.5"), core::Error);
  EXPECT_THROW(ParseTestPkiRegion("48.1,11.5,0"), core::Error);
  EXPECT_THROW(ParseTestPkiRegion("95,11.5,10"), core::Error);
}

// --- signing and verifying packets -----------------------------------------------------------

struct Station {
  std::shared_ptr<const Credentials> cred;
  std::unique_ptr<Its1609Signer> signer;
  explicit Station(const std::string& dir) {
    cred = std::make_shared<const Credentials>(Credentials::Load(SecurityFilesInDir(dir), kNowUs));
    signer = std::make_unique<Its1609Signer>(cred, SignerConfig{520.0, 1000000, true});
  }
};

// An unsecured SHB packet from 48.137154, 11.576124 to `port` with a 5-octet message.
Bytes Packet(uint16_t port, int32_t lat = 481371540) {
  GnConfig gn;
  GnPositionVector pv;
  pv.latitude = lat;
  pv.longitude = 115761240;
  return BuildShbBtpB(gn, pv, 123456, port, {1, 2, 3, 4, 5}, 2, 1000);
}

TEST(Secured, SignedPacketLayoutAndSignature) {
  const std::string d = TempDir("layout");
  MakePki(d);
  Station st(d);
  const Bytes plain = Packet(kBtpPortDenm);
  const Bytes sec = st.signer->Secure(PacketSigner::Message::kDenm, kNowUs + 250, plain);
  EXPECT_EQ(sec[0], 0x12);  // GN version 1, next header 2 (secured)
  EXPECT_EQ(Bytes(sec.begin() + 1, sec.begin() + 4), Bytes(plain.begin() + 1, plain.begin() + 4));
  const SignedData s = ParseSignedData(sec.data() + 4, sec.size() - 4);
  EXPECT_EQ(s.payload, Bytes(plain.begin() + 4, plain.end()));  // common header .. message
  EXPECT_EQ(s.header.psid, 37u);
  EXPECT_EQ(*s.header.generation_time, static_cast<uint64_t>(Time64FromUtcUs(kNowUs + 250)));
  ASSERT_TRUE(s.header.generation_location);
  EXPECT_EQ(s.header.generation_location->latitude, 481371540);
  EXPECT_EQ(s.header.generation_location->longitude, 115761240);
  EXPECT_EQ(s.header.generation_location->elevation, 5200);
  ASSERT_EQ(s.signer, SignedData::Signer::kCertificate);  // DENM: always the certificate
  EXPECT_EQ(s.signer_certificates[0].encoding, st.cred->at.encoding);
  const Bytes input = SignatureInput(s.tbs_encoding, &st.cred->at.encoding);
  EXPECT_TRUE(VerifyP256(st.cred->at.verification_key, input, s.signature));
  Bytes flipped = s.tbs_encoding;
  flipped[flipped.size() / 2] ^= 0x01;
  EXPECT_FALSE(VerifyP256(st.cred->at.verification_key,
                          SignatureInput(flipped, &st.cred->at.encoding), s.signature));
}

TEST(Secured, CpmCarriesTheCertificateOncePerSecond) {
  const std::string d = TempDir("cert_rate");
  MakePki(d);
  Station st(d);
  std::vector<int> with_cert;
  for (int i = 0; i < 25; ++i) {  // 10 Hz for 2.5 s
    const Bytes sec =
        st.signer->Secure(PacketSigner::Message::kCpm, kNowUs + i * 100000, Packet(kBtpPortCpm));
    const SignedData s = ParseSignedData(sec.data() + 4, sec.size() - 4);
    EXPECT_FALSE(s.header.generation_location);  // DENM only
    if (s.signer == SignedData::Signer::kCertificate)
      with_cert.push_back(i);
    else
      EXPECT_EQ(s.signer_digest, st.cred->at_id);
  }
  EXPECT_EQ(with_cert, (std::vector<int>{0, 10, 20}));
  st.signer->RequestCertificate();  // a new station appeared
  const Bytes sec =
      st.signer->Secure(PacketSigner::Message::kCpm, kNowUs + 2600000, Packet(kBtpPortCpm));
  EXPECT_EQ(ParseSignedData(sec.data() + 4, sec.size() - 4).signer,
            SignedData::Signer::kCertificate);
}

SecuredReceiver Receiver(const std::string& dir, bool require_signed = true, size_t cache = 256) {
  const SecurityFiles f = SecurityFilesInDir(dir);
  std::vector<Certificate> trust;
  for (const auto& t : f.trust) trust.push_back(LoadCertificateFile(t));
  return SecuredReceiver(trust, {require_signed, cache});
}

TEST(Secured, VerifierLearnsCertificatesAndRefusesEachDefect) {
  const std::string d = TempDir("verify");
  MakePki(d);
  Station st(d);
  SecuredReceiver rx = Receiver(d);
  auto sign = [&](PacketSigner::Message m, int64_t t, const Bytes& p) {
    return st.signer->Secure(m, t, p);
  };
  using M = PacketSigner::Message;
  const Bytes first = sign(M::kCam, kNowUs, Packet(kBtpPortCam));            // certificate
  const Bytes digest = sign(M::kCam, kNowUs + 100000, Packet(kBtpPortCam));  // digest
  // The digest-signed one first: its certificate is not known yet.
  EXPECT_EQ(rx.Receive(digest.data(), digest.size(), kNowUs).reject,
            SecurityReject::kUnknownSigner);
  const auto ok = rx.Receive(first.data(), first.size(), kNowUs);
  EXPECT_EQ(ok.reject, SecurityReject::kNone) << ok.detail;
  EXPECT_EQ(ok.packet, Packet(kBtpPortCam));  // the unsecured packet the CAM parser takes
  EXPECT_EQ(ok.psid, 36u);
  EXPECT_EQ(rx.stats().certificates_learnt, 1);
  EXPECT_EQ(rx.Receive(digest.data(), digest.size(), kNowUs).reject, SecurityReject::kNone);
  // One bit anywhere in the signed part, the signature or the message.
  for (size_t pos : {size_t{10}, digest.size() - 40, digest.size() - 1}) {
    Bytes bad = digest;
    bad[pos] ^= 0x01;
    const auto r = rx.Receive(bad.data(), bad.size(), kNowUs);
    EXPECT_NE(r.reject, SecurityReject::kNone) << pos;
  }
  Bytes bad_sig = digest;
  bad_sig[bad_sig.size() - 1] ^= 0x01;  // sSig
  EXPECT_EQ(rx.Receive(bad_sig.data(), bad_sig.size(), kNowUs).reject,
            SecurityReject::kBadSignature);
  // Unsigned.
  const Bytes plain = Packet(kBtpPortCam);
  EXPECT_EQ(rx.Receive(plain.data(), plain.size(), kNowUs).reject, SecurityReject::kUnsigned);
  SecuredReceiver lax = Receiver(d, false);
  const auto passed = lax.Receive(plain.data(), plain.size(), kNowUs);
  EXPECT_EQ(passed.reject, SecurityReject::kNone);
  EXPECT_EQ(lax.stats().unsigned_passed, 1);
  // A DENM signed as a CAM (psid 36 on port 2002).
  const Bytes wrong = sign(M::kCam, kNowUs, Packet(kBtpPortDenm));
  EXPECT_EQ(rx.Receive(wrong.data(), wrong.size(), kNowUs).reject, SecurityReject::kPsidMismatch);
  // Generated after the AT expired (30 days): our signer refuses; one that does not care
  // produces what the receiver must refuse.
  EXPECT_THROW(sign(M::kDenm, kPkiStartUs + 31 * 86400000000LL, Packet(kBtpPortDenm)), core::Error);
  Its1609Signer careless(st.cred, SignerConfig{0, 1000000, false});
  const Bytes late =
      careless.Secure(M::kDenm, kPkiStartUs + 31 * 86400000000LL, Packet(kBtpPortDenm));
  EXPECT_EQ(Receiver(d).Receive(late.data(), late.size(), kNowUs).reject,
            SecurityReject::kCertificateExpired);
  // Another PKI's station: not trusted.
  const std::string d2 = TempDir("verify_other");
  MakePki(d2);
  Station other(d2);
  const Bytes foreign = other.signer->Secure(M::kCam, kNowUs, Packet(kBtpPortCam));
  EXPECT_EQ(rx.Receive(foreign.data(), foreign.size(), kNowUs).reject,
            SecurityReject::kUntrustedChain);
  // Garbage after the basic header.
  Bytes junk = {0x12, 0, 0, 1, 0x03, 0x81, 0x00, 0x40};
  EXPECT_EQ(rx.Receive(junk.data(), junk.size(), kNowUs).reject, SecurityReject::kMalformed);
  const auto& s = rx.stats();
  EXPECT_EQ(s.rejected[static_cast<size_t>(SecurityReject::kUnsigned)], 1);
  EXPECT_EQ(s.rejected[static_cast<size_t>(SecurityReject::kUnknownSigner)], 1);
}

TEST(Secured, RegionAndPermission) {
  const std::string d = TempDir("region");
  MakePki(d, TestPkiRegion{48.137154, 11.576124, 1000});
  Station st(d);
  SecuredReceiver rx = Receiver(d);
  using M = PacketSigner::Message;
  const Bytes in = st.signer->Secure(M::kDenm, kNowUs, Packet(kBtpPortDenm));
  EXPECT_EQ(rx.Receive(in.data(), in.size(), kNowUs).reject, SecurityReject::kNone);
  // 0.0095 deg north: 1056 m from the centre.
  const Bytes out = st.signer->Secure(M::kDenm, kNowUs, Packet(kBtpPortDenm, 481371540 + 95000));
  EXPECT_EQ(rx.Receive(out.data(), out.size(), kNowUs).reject, SecurityReject::kOutsideRegion);

  // An AT without CP permission, issued by the same AA.
  const Certificate aa = LoadCertificateFile(d + "/aa.cert");
  const P256Key aa_key = P256Key::LoadPem(d + "/aa.key");
  Credentials c;
  c.key = P256Key::Generate();
  c.at.issuer_digest = HashedId8Of(aa.encoding);
  c.at.start_time32 = Time32FromUtcUs(kPkiStartUs);
  c.at.duration_value = 48;  // hours from a day before now
  PsidSsp cam;
  cam.psid = kPsidCam;
  c.at.app_permissions = {cam};
  c.at.verification_key = c.key.PublicPoint();
  c.at.tbs_encoding = EncodeToBeSignedCertificate(c.at);
  c.at.signature = aa_key.Sign(SignatureInput(c.at.tbs_encoding, &aa.encoding));
  c.at.has_signature = true;
  c.at.encoding = EncodeCertificate(c.at);
  c.at_id = HashedId8Of(c.at.encoding);
  Its1609Signer cam_only(std::make_shared<const Credentials>(std::move(c)), {});
  const Bytes cpm = cam_only.Secure(M::kCpm, kNowUs, Packet(kBtpPortCpm));
  EXPECT_EQ(rx.Receive(cpm.data(), cpm.size(), kNowUs).reject, SecurityReject::kNotPermitted);
  // A refused message teaches nothing: the CAM must carry the certificate again.
  cam_only.RequestCertificate();
  const Bytes camp = cam_only.Secure(M::kCam, kNowUs, Packet(kBtpPortCam));
  EXPECT_EQ(rx.Receive(camp.data(), camp.size(), kNowUs).reject, SecurityReject::kNone);
}

TEST(Secured, CertificateCacheIsBounded) {
  const std::string d = TempDir("cache");
  MakePki(d);
  SecuredReceiver rx = Receiver(d, true, 2);
  std::vector<std::unique_ptr<Its1609Signer>> signers;
  const Certificate aa = LoadCertificateFile(d + "/aa.cert");
  const P256Key aa_key = P256Key::LoadPem(d + "/aa.key");
  for (int i = 0; i < 3; ++i) {  // three stations with ATs of the same AA
    Credentials c;
    c.key = P256Key::Generate();
    c.at.issuer_digest = HashedId8Of(aa.encoding);
    c.at.start_time32 = Time32FromUtcUs(kPkiStartUs);
    c.at.duration_value = 48;
    PsidSsp cam;
    cam.psid = kPsidCam;
    c.at.app_permissions = {cam};
    c.at.verification_key = c.key.PublicPoint();
    c.at.tbs_encoding = EncodeToBeSignedCertificate(c.at);
    c.at.signature = aa_key.Sign(SignatureInput(c.at.tbs_encoding, &aa.encoding));
    c.at.has_signature = true;
    c.at.encoding = EncodeCertificate(c.at);
    c.at_id = HashedId8Of(c.at.encoding);
    signers.push_back(std::make_unique<Its1609Signer>(
        std::make_shared<const Credentials>(std::move(c)), SignerConfig{}));
    const Bytes m = signers.back()->Secure(PacketSigner::Message::kCam, kNowUs, Packet(2001));
    EXPECT_EQ(rx.Receive(m.data(), m.size(), kNowUs).reject, SecurityReject::kNone);
  }
  EXPECT_EQ(rx.trust().cached(), 2u);
  EXPECT_EQ(rx.trust().evicted(), 1);
  // The first station's certificate was evicted: its digest-signed CAM is unknown again.
  const Bytes m0 =
      signers[0]->Secure(PacketSigner::Message::kCam, kNowUs + 100000, Packet(kBtpPortCam));
  EXPECT_EQ(rx.Receive(m0.data(), m0.size(), kNowUs).reject, SecurityReject::kUnknownSigner);
  const Bytes m2 =
      signers[2]->Secure(PacketSigner::Message::kCam, kNowUs + 100000, Packet(kBtpPortCam));
  EXPECT_EQ(rx.Receive(m2.data(), m2.size(), kNowUs).reject, SecurityReject::kNone);
}

}  // namespace
}  // namespace p2cws::v2x::sec
