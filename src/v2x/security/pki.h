// Certificates and keys as files: the test PKI (`p2cws pki init`), loading a station's
// credentials at start (every defect a core::Error naming the file), and the trust store that
// checks certificate chains (root -> AA -> AT) for received messages.
//
//   CreateTestPki({.out_dir = "pki", .valid_days = 365});       // root/aa/at .cert and .key
//   Credentials cred = Credentials::Load(SecurityFilesInDir("pki"), now_utc_us);
//   TrustStore trust(cred.trust);
//   std::string why;  if (trust.CheckChain(cert, now_time32, &why) != ChainStatus::kOk) ...
//
// Key files must be PEM PKCS#8 P-256 keys not readable by others (mode & 0007 == 0); the key
// itself never appears in a message or a log line.
#pragma once

#include <list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "v2x/security/crypto.h"
#include "v2x/security/ieee1609.h"

namespace p2cws::v2x::sec {

struct TestPkiRegion {
  double lat_deg = 0, lon_deg = 0, radius_m = 0;
};
// "LAT,LON,RADIUS_M" (degrees, metres 1..65535). Throws core::Error.
TestPkiRegion ParseTestPkiRegion(const std::string& text);

struct TestPkiOptions {
  std::string out_dir;
  int valid_days = 365;                 // of the AT; the AA gets 2x, the root 4x (1..2730 days)
  std::optional<TestPkiRegion> region;  // the AT's (and AA's) circular region
  int64_t now_utc_us = 0;               // validity starts here (0: the system clock)
  // The AT's ITS-AIDs: the RSU's (CA, DEN, CP) by default; {137, 138} make a traffic-light
  // controller's AT (SPATEM, MAPEM) for a lab. Each must be one of 36, 37, 639, 137, 138.
  std::vector<uint64_t> at_its_aids = {kPsidCam, kPsidDenm, kPsidCpm};
};
// "36,37,639" -> {36, 37, 639}; only the five ITS-AIDs above. Throws core::Error.
std::vector<uint64_t> ParseItsAids(const std::string& text);

struct TestPkiResult {
  std::string dir;
  HashedId8 root_id{}, aa_id{}, at_id{};
  uint32_t at_start_time32 = 0;
  int64_t at_end_time32 = 0;
};
// Writes DIR/root.cert, aa.cert, at.cert (COER) and root.key, aa.key, at.key (mode 0600).
TestPkiResult CreateTestPki(const TestPkiOptions& options);

struct SecurityFiles {
  std::string certificate;         // the station's authorization ticket
  std::string key;                 // its private key
  std::vector<std::string> trust;  // root and AA certificates
};
// DIR/at.cert, DIR/at.key, trust DIR/root.cert + DIR/aa.cert.
SecurityFiles SecurityFilesInDir(const std::string& dir);

// Reads and parses one certificate file. core::Error "FILE: not a COER certificate: ...".
Certificate LoadCertificateFile(const std::string& path);
// Refuses a key file readable or writable by others (and one that is not a regular file).
void CheckKeyFilePermissions(const std::string& path);
// "2026-01-01T00:00:00Z" for a Time32.
std::string Time32ToIso(int64_t time32);

enum class ChainStatus {
  kOk,
  kUnknownIssuer,  // no trusted certificate with the issuer's HashedId8
  kBadSignature,   // a certificate's signature does not verify with its issuer's key
  kExpired,        // now is after a certificate's validity period
  kNotYetValid,    // ... or before it
  kNotPermitted,   // the issuer may not issue certificates (no certIssuePermissions)
};
const char* ChainStatusName(ChainStatus s);

class TrustStore {
 public:
  // `anchors`: trusted certificates (roots and AAs; each self-signed one's signature is
  // checked, an AA's against its root when present). Throws core::Error for one that fails.
  explicit TrustStore(std::vector<Certificate> anchors, size_t cache_capacity = 256);
  // Checks `c` (an end-entity or CA certificate) up to a trusted certificate: signature of
  // each link, validity at `now_time32`, issue permission of the issuer.
  ChainStatus CheckChain(const Certificate& c, int64_t now_time32, std::string* detail) const;
  // Authorization tickets learnt from certificate-signed messages (bounded, least recently
  // learnt evicted). Find looks in the cache, then the anchors.
  void Learn(const Certificate& c);
  const Certificate* Find(const HashedId8& id) const;
  // The verification key of a certificate Find() knows, decompressed once and kept while the
  // certificate is (nullptr for an unknown id or a key not on the curve).
  std::shared_ptr<const P256PublicKey> Key(const HashedId8& id);
  size_t cached() const { return cache_.size(); }
  int64_t evicted() const { return evicted_; }
  const std::map<HashedId8, Certificate>& anchors() const { return anchors_; }

 private:
  std::map<HashedId8, Certificate> anchors_;
  size_t capacity_;
  std::map<HashedId8, Certificate> cache_;
  std::list<HashedId8> order_;                                      // learning order, oldest first
  std::map<HashedId8, std::shared_ptr<const P256PublicKey>> keys_;  // of cache_ and anchors_
  int64_t evicted_ = 0;
};

// A station's own credentials, checked at start.
struct Credentials {
  Certificate at;
  HashedId8 at_id{};
  P256Key key;
  std::vector<Certificate> trust;
  SecurityFiles files;

  // Throws core::Error naming the file for: a missing or unreadable file, a certificate that
  // is not COER, a world-readable key, a key not matching the certificate, an AT not valid at
  // `now_utc_us`, an AT whose issuer (or whose issuer's issuer) is not in the trust list or
  // whose chain does not verify, and an AT without the ITS-AIDs in `required_psids`.
  static Credentials Load(const SecurityFiles& files, int64_t now_utc_us,
                          const std::vector<uint64_t>& required_psids = {kPsidDenm, kPsidCpm});
};

}  // namespace p2cws::v2x::sec
