// The IEEE 1609.2 (2016, with the ETSI TS 103 097 V1.3.1 profile) structures P2CWS writes and
// reads, COER-encoded (coer.h): EtsiTs103097Certificate and Ieee1609Dot2Data (unsecured and
// signed data). Encoders produce exactly the profile below; parsers accept any valid COER of
// these types (unknown extensions skipped), refusing what the profile forbids or P2CWS cannot
// check (identified regions, implicit certificates, non-P-256 keys are reported, not crashed on).
//
//   Certificate (CertificateBase): preamble (signature present) | version 3 | type explicit |
//     issuer (self sha256 | sha256AndDigest HashedId8) | toBeSigned | signature
//   ToBeSignedCertificate: preamble (ext, region, assuranceLevel, appPermissions,
//     certIssuePermissions, certRequestPermissions, canRequestRollover, encryptionKey) |
//     id (name | none) | cracaId 000000 | crlSeries 0 | validityPeriod (Time32 start, Duration)
//     | region (circular) | appPermissions (PsidSsp...) | certIssuePermissions (all, minChain)
//     | verifyKeyIndicator verificationKey ecdsaNistP256 compressed point
//   Ieee1609Dot2Data: version 3 | content signedData { hashId sha256, tbsData { payload
//     { data: Ieee1609Dot2Data unsecuredData }, headerInfo { psid, generationTime,
//     [generationLocation] } }, signer (digest | certificate), signature ecdsaNistP256 (x-only
//     r, s) }
//
// Hashes (1609.2 § 6.3.29 / § 5.3.1): HashedId8 = the low-order (last) 8 octets of SHA-256 of
// the COER certificate; a signature is ECDSA P-256 with SHA-256 over
// SHA-256(tbs) || SHA-256(signer certificate) (SHA-256 of the empty string when self-signed).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace p2cws::v2x::sec {

using HashedId8 = std::array<uint8_t, 8>;
using Bytes = std::vector<uint8_t>;

// ITS-AIDs (ETSI TS 102 965).
constexpr uint64_t kPsidCam = 36;
constexpr uint64_t kPsidDenm = 37;
constexpr uint64_t kPsidCpm = 639;
constexpr uint64_t kPsidSpatem = 137;  // TLM: traffic light manoeuvre (SPATEM)
constexpr uint64_t kPsidMapem = 138;   // GLI: road and lane topology (MAPEM)
constexpr uint64_t kPsidCrl = 622;
constexpr uint64_t kPsidCertRequest = 623;
constexpr uint64_t kPsidCtl = 624;

// 1609.2 Time32: TAI seconds since 2004-01-01; Time64: TAI microseconds since then.
int64_t Time64FromUtcUs(int64_t utc_us);
uint32_t Time32FromUtcUs(int64_t utc_us);
int64_t UtcUsFromTime64(int64_t time64_us);

// EccP256CurvePoint: x-only (0), compressed-y-0 (2), compressed-y-1 (3), uncompressed (4).
struct EccP256Point {
  unsigned form = 2;
  std::array<uint8_t, 32> x{};
  std::array<uint8_t, 32> y{};  // uncompressed only
};

struct EcdsaP256Signature {
  EccP256Point r;  // x-only when we write it
  std::array<uint8_t, 32> s{};
};

struct PsidSsp {
  uint64_t psid = 0;
  bool has_ssp = false;
  bool bitmap = true;  // bitmapSsp (extension alternative) or opaque
  Bytes ssp;
};

struct TwoDLocation {
  int32_t latitude = 0;   // 0.1 micro-degree
  int32_t longitude = 0;  // 0.1 micro-degree
};

// GeographicRegion: what P2CWS checks. Identified regions (country codes) are parsed as
// `kIdentified` and not checked (there is no country map on an RSU).
struct GeographicRegion {
  enum class Kind { kCircular, kRectangular, kPolygonal, kIdentified };
  Kind kind = Kind::kCircular;
  TwoDLocation center;  // circular
  uint16_t radius_m = 0;
  std::vector<std::pair<TwoDLocation, TwoDLocation>> rectangles;  // north-west, south-east
  std::vector<TwoDLocation> polygon;
};
bool RegionContains(const GeographicRegion& region, const TwoDLocation& p);

struct Certificate {
  bool issuer_self = false;
  HashedId8 issuer_digest{};        // sha256AndDigest
  std::optional<std::string> name;  // CertificateId name (else: none / linkage / binary)
  uint32_t start_time32 = 0;
  unsigned duration_choice = 4;  // Duration: 0 µs, 1 ms, 2 s, 3 min, 4 h, 5 sixtyHours, 6 years
  uint16_t duration_value = 0;
  std::optional<GeographicRegion> region;
  std::vector<PsidSsp> app_permissions;
  bool has_issue_permissions = false;  // certIssuePermissions present: a CA certificate
  bool issue_all = false;              // ... with subjectPermissions all
  std::vector<uint64_t> issue_psids;   // ... or these explicitly
  int64_t min_chain_length = 1;        // of the first PsidGroupPermissions
  EccP256Point verification_key;       // ecdsaNistP256
  bool has_signature = false;
  EcdsaP256Signature signature;

  // Filled by ParseCertificate (and EncodeCertificate's caller): the exact octets.
  Bytes tbs_encoding;
  Bytes encoding;

  int64_t DurationSeconds() const;
  // [start, end) in Time32 seconds.
  int64_t EndTime32() const { return static_cast<int64_t>(start_time32) + DurationSeconds(); }
  const PsidSsp* Permission(uint64_t psid) const;
};

// COER of ToBeSignedCertificate / the whole certificate (signature as set).
Bytes EncodeToBeSignedCertificate(const Certificate& c);
Bytes EncodeCertificate(const Certificate& c);
// Parses one complete certificate (nothing after it). Throws CoerError.
Certificate ParseCertificate(const uint8_t* data, size_t size);
inline Certificate ParseCertificate(const Bytes& b) { return ParseCertificate(b.data(), b.size()); }

// Data to be signed, one message.
struct SignedDataHeader {
  uint64_t psid = 0;
  std::optional<uint64_t> generation_time;  // Time64
  std::optional<uint64_t> expiry_time;
  struct Location {
    int32_t latitude = 0, longitude = 0;  // 0.1 micro-degree
    uint16_t elevation = 0xF000;          // 1609.2 Elevation (0.1 m; 0xF000 unknown)
  };
  std::optional<Location> generation_location;
};

struct SignedData {
  Bytes payload;  // the unsecuredData inside tbsData.payload.data
  SignedDataHeader header;
  enum class Signer { kDigest, kCertificate, kSelf };
  Signer signer = Signer::kDigest;
  HashedId8 signer_digest{};
  std::vector<Certificate> signer_certificates;  // kCertificate: [0] is the signer's
  EcdsaP256Signature signature;
  Bytes tbs_encoding;  // ToBeSignedData, exact octets
};

// ToBeSignedData COER for `payload` / `header`.
Bytes EncodeToBeSignedData(const Bytes& payload, const SignedDataHeader& header);
// Ieee1609Dot2Data signedData around an already encoded ToBeSignedData.
Bytes EncodeSignedData(const Bytes& tbs, SignedData::Signer signer, const HashedId8& digest,
                       const Bytes& certificate, const EcdsaP256Signature& signature);
Bytes EncodeUnsecuredData(const Bytes& payload);

// Parses an Ieee1609Dot2Data (complete buffer) that must be signedData with an unsecuredData
// payload. Throws CoerError (naming the field) for anything else.
SignedData ParseSignedData(const uint8_t* data, size_t size);

// Elevation (1609.2 § 6.4.33) from metres: 0.1 m steps, 0..6143.9 m as 0x0000..0xEFFF,
// -409.5..-0.1 m as 0xF001..0xFFFF, 0xF000 unknown.
uint16_t ElevationFromMetres(double metres);

}  // namespace p2cws::v2x::sec
