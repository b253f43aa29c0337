// GeoNetworking secured packets (EN 302 636-4-1 § 9.4 with TS 103 097 V1.3.1): the basic
// header's next header says "secured" (2) and is followed by an Ieee1609Dot2Data signedData
// whose unsecuredData is the rest of the packet — common header, SHB extended header, BTP-B
// header and the message. Its1609Signer makes them; SecuredReceiver checks received ones.
//
// Signing (Its1609Signer::Secure):
//   psid 36 CAM / 37 DENM / 639 CPM; generationTime = the message's time as TAI µs since 2004
//   (its_time.h rules); DENM also generationLocation (the SHB source position, the site's
//   elevation); signer: DENM always `certificate`, CAM/CPM `digest`, with the `certificate`
//   when none was sent in the last `certificate_interval_us` (1 s) or RequestCertificate() was
//   called (a new station appeared). ECDSA P-256 over SHA-256(tbs) || SHA-256(at.cert).
//
// Verifying (SecuredReceiver::Receive): parse, psid consistent with the BTP port and permitted
// by the AT, signer known (certificate: chain checked and learnt; digest: in the cache),
// signature, AT validity at the generation time, generation (or source) position inside the
// AT's region. Unsecured packets pass only when `require_signed` is false.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "v2x/security/pki.h"
#include "v2x/transmitter.h"

namespace p2cws::v2x::sec {

struct SignerConfig {
  double elevation_m = 0;                     // the RSU's, for DENM generationLocation
  int64_t certificate_interval_us = 1000000;  // CAM/CPM: the full certificate at least this often
  // Refuse (throw, counted by the transmitter as sign_failures) to sign at a time outside the
  // AT's validity: receivers would drop the message. Off only in tests that need such messages.
  bool refuse_outside_validity = true;
};

struct SignerStats {
  int64_t signed_messages = 0;
  int64_t with_certificate = 0;
  int64_t with_digest = 0;
};

class Its1609Signer : public PacketSigner {
 public:
  Its1609Signer(std::shared_ptr<const Credentials> credentials, SignerConfig config);
  std::vector<uint8_t> Secure(Message message, int64_t utc_us,
                              const std::vector<uint8_t>& unsecured_packet) override;
  std::string Describe() const override;
  // The next CAM/CPM carries the full certificate (thread-safe).
  void RequestCertificate() { certificate_requested_ = true; }
  SignerStats stats() const;

 private:
  std::shared_ptr<const Credentials> cred_;
  SignerConfig config_;
  int64_t last_certificate_us_ = INT64_MIN;
  std::atomic<bool> certificate_requested_{false};
  std::atomic<int64_t> signed_{0}, with_certificate_{0}, with_digest_{0};
};

// Why a received packet was refused.
enum class SecurityReject {
  kNone = 0,
  kUnsigned,            // an unsecured packet while signatures are required
  kMalformed,           // the secured packet does not parse (COER, GN lengths)
  kUnsupported,         // encrypted, other hash / curve, external payload, ...
  kUnknownSigner,       // digest of a certificate not (yet) learnt
  kUntrustedChain,      // the signer's certificate does not chain to a trusted root
  kBadSignature,        // the message signature does not verify
  kCertificateExpired,  // generation time outside the AT's validity
  kOutsideRegion,       // generated outside the AT's region
  kNotPermitted,        // the AT has no permission for the psid
  kPsidMismatch,        // psid does not match the BTP port (e.g. a DENM signed as CAM)
  kNoGenerationTime,    // headerInfo without generationTime
  kCount
};
const char* SecurityRejectName(SecurityReject r);

struct SecuredReceiverConfig {
  bool require_signed = true;
  size_t certificate_cache = 256;  // learnt ATs (HashedId8 -> certificate), oldest evicted
};

struct SecurityStats {
  int64_t verified = 0;
  int64_t unsigned_passed = 0;  // unsecured, accepted because require_signed is false
  int64_t certificates_learnt = 0;
  std::array<int64_t, static_cast<size_t>(SecurityReject::kCount)> rejected{};
};

class SecuredReceiver {
 public:
  SecuredReceiver(std::vector<Certificate> trust, SecuredReceiverConfig config);
  struct Result {
    SecurityReject reject = SecurityReject::kNone;
    std::string detail;
    bool was_signed = false;
    uint64_t psid = 0;
    // The packet as an unsecured GN packet (basic header NH 1): what the message parsers take.
    std::vector<uint8_t> packet;
  };
  // `datagram`: a GeoNetworking packet (starting at the basic header). Never throws.
  Result Receive(const uint8_t* datagram, size_t size, int64_t now_utc_us);
  const SecurityStats& stats() const { return stats_; }
  const TrustStore& trust() const { return trust_; }

 private:
  Result Reject(SecurityReject r, std::string detail);
  Result Process(const uint8_t* datagram, size_t size, int64_t now_utc_us);
  TrustStore trust_;
  SecuredReceiverConfig config_;
  SecurityStats stats_;
};

// For tests and tools: the Ieee1609Dot2Data of a secured GN packet (after the 4-octet basic
// header), or nullptr/0 when the packet is not secured.
bool IsSecuredGnPacket(const uint8_t* packet, size_t size);

}  // namespace p2cws::v2x::sec
