#include "v2x/security/secured.h"

#include <climits>
#include <cstring>

#include "v2x/geonet.h"
#include "v2x/security/coer.h"

namespace p2cws::v2x::sec {

namespace {

constexpr uint8_t kNhCommon = 1;
constexpr uint8_t kNhSecured = 2;
constexpr size_t kBasicHeaderBytes = 4;
constexpr size_t kShbLatitudeOffset = 24;  // basic 4 + common 8 + GN address 8 + TST 4

uint64_t PsidOf(PacketSigner::Message m) {
  switch (m) {
    case PacketSigner::Message::kCam:
      return kPsidCam;
    case PacketSigner::Message::kDenm:
      return kPsidDenm;
    case PacketSigner::Message::kCpm:
      return kPsidCpm;
    case PacketSigner::Message::kMapem:
      return kPsidMapem;
    case PacketSigner::Message::kSpatem:
      return kPsidSpatem;
  }
  return 0;
}

// The ITS-AID a BTP-B port stands for (0: a port we do not map).
uint64_t PsidOfPort(uint16_t port) {
  switch (port) {
    case kBtpPortCam:
      return kPsidCam;
    case kBtpPortDenm:
      return kPsidDenm;
    case kBtpPortCpm:
      return kPsidCpm;
    case kBtpPortMapem:
      return kPsidMapem;
    case kBtpPortSpatem:
      return kPsidSpatem;
    default:
      return 0;
  }
}

int32_t Get32(const uint8_t* p) {
  return static_cast<int32_t>(static_cast<uint32_t>(p[0]) << 24 | p[1] << 16 | p[2] << 8 | p[3]);
}

}  // namespace

bool IsSecuredGnPacket(const uint8_t* p, size_t n) {
  return n >= kBasicHeaderBytes && (p[0] & 0x0F) == kNhSecured;
}

const char* SecurityRejectName(SecurityReject r) {
  switch (r) {
    case SecurityReject::kNone:
      return "none";
    case SecurityReject::kUnsigned:
      return "unsigned";
    case SecurityReject::kMalformed:
      return "malformed";
    case SecurityReject::kUnsupported:
      return "unsupported";
    case SecurityReject::kUnknownSigner:
      return "unknown_signer";
    case SecurityReject::kUntrustedChain:
      return "untrusted_chain";
    case SecurityReject::kBadSignature:
      return "bad_signature";
    case SecurityReject::kCertificateExpired:
      return "certificate_expired";
    case SecurityReject::kOutsideRegion:
      return "outside_region";
    case SecurityReject::kNotPermitted:
      return "not_permitted";
    case SecurityReject::kPsidMismatch:
      return "psid_mismatch";
    case SecurityReject::kNoGenerationTime:
      return "no_generation_time";
    case SecurityReject::kCount:
      break;
  }
  return "?";
}

Its1609Signer::Its1609Signer(std::shared_ptr<const Credentials> credentials, SignerConfig config)
    : cred_(std::move(credentials)), config_(config) {
  if (!cred_ || !cred_->key.valid()) throw core::Error("signer: no credentials");
  if (config_.certificate_interval_us <= 0 || config_.certificate_interval_us > 1000000)
    throw core::Error("signer: certificate interval must be in (0, 1 s]");
}

std::vector<uint8_t> Its1609Signer::Secure(Message message, int64_t utc_us,
                                           const std::vector<uint8_t>& pkt) {
  if (pkt.size() < kGnShbBtpHeaderBytes || (pkt[0] & 0x0F) != kNhCommon)
    throw core::Error("signer: not an unsecured SHB packet");
  if (config_.refuse_outside_validity) {
    const int64_t t32 = Time32FromUtcUs(utc_us);
    if (t32 < cred_->at.start_time32 || t32 >= cred_->at.EndTime32())
      throw core::Error("signer: " + cred_->files.certificate + " is not valid at " +
                        Time32ToIso(t32) + " (valid " + Time32ToIso(cred_->at.start_time32) +
                        " .. " + Time32ToIso(cred_->at.EndTime32()) + ")");
  }
  SignedDataHeader h;
  h.psid = PsidOf(message);
  h.generation_time = static_cast<uint64_t>(Time64FromUtcUs(utc_us));
  if (message == Message::kDenm) {
    SignedDataHeader::Location l;
    l.latitude = Get32(pkt.data() + kShbLatitudeOffset);
    l.longitude = Get32(pkt.data() + kShbLatitudeOffset + 4);
    l.elevation = ElevationFromMetres(config_.elevation_m);
    h.generation_location = l;
  }
  const Bytes inner(pkt.begin() + kBasicHeaderBytes, pkt.end());
  const Bytes tbs = EncodeToBeSignedData(inner, h);
  SignedData::Signer signer = SignedData::Signer::kDigest;
  if (message == Message::kDenm) {
    signer = SignedData::Signer::kCertificate;
  } else if (certificate_requested_.exchange(false) || utc_us < last_certificate_us_ ||
             last_certificate_us_ == INT64_MIN ||
             utc_us - last_certificate_us_ >= config_.certificate_interval_us) {
    signer = SignedData::Signer::kCertificate;
    last_certificate_us_ = utc_us;
  }
  const EcdsaP256Signature sig = cred_->key.Sign(SignatureInput(tbs, &cred_->at.encoding));
  std::vector<uint8_t> out(pkt.begin(), pkt.begin() + kBasicHeaderBytes);
  out[0] = static_cast<uint8_t>((pkt[0] & 0xF0) | kNhSecured);
  const Bytes secured = EncodeSignedData(tbs, signer, cred_->at_id, cred_->at.encoding, sig);
  out.insert(out.end(), secured.begin(), secured.end());
  ++signed_;
  ++(signer == SignedData::Signer::kCertificate ? with_certificate_ : with_digest_);
  return out;
}

std::string Its1609Signer::Describe() const {
  return "signed (AT " + Hex(cred_->at_id) + ", " + cred_->files.certificate + ")";
}

SignerStats Its1609Signer::stats() const {
  SignerStats s;
  s.signed_messages = signed_;
  s.with_certificate = with_certificate_;
  s.with_digest = with_digest_;
  return s;
}

SecuredReceiver::SecuredReceiver(std::vector<Certificate> trust, SecuredReceiverConfig config)
    : trust_(std::move(trust), config.certificate_cache), config_(config) {}

SecuredReceiver::Result SecuredReceiver::Reject(SecurityReject r, std::string detail) {
  ++stats_.rejected[static_cast<size_t>(r)];
  Result res;
  res.reject = r;
  res.detail = std::move(detail);
  return res;
}

SecuredReceiver::Result SecuredReceiver::Receive(const uint8_t* d, size_t n, int64_t now_utc_us) {
  try {
    return Process(d, n, now_utc_us);
  } catch (const std::exception& e) {
    return Reject(SecurityReject::kMalformed, e.what());
  }
}

SecuredReceiver::Result SecuredReceiver::Process(const uint8_t* d, size_t n, int64_t) {
  if (!IsSecuredGnPacket(d, n)) {
    if (config_.require_signed) return Reject(SecurityReject::kUnsigned, "unsecured packet");
    ++stats_.unsigned_passed;
    Result r;
    r.packet.assign(d, d + n);
    return r;
  }
  SignedData s;
  try {
    s = ParseSignedData(d + kBasicHeaderBytes, n - kBasicHeaderBytes);
  } catch (const CoerError& e) {
    const std::string what = e.what();
    const bool unsupported = what.find("supported") != std::string::npos ||
                             what.find("not signed") != std::string::npos ||
                             what.find("not signedData") != std::string::npos;
    return Reject(unsupported ? SecurityReject::kUnsupported : SecurityReject::kMalformed, what);
  }
  Result r;
  r.was_signed = true;
  r.psid = s.header.psid;
  r.packet.assign(d, d + kBasicHeaderBytes);
  r.packet[0] = static_cast<uint8_t>((d[0] & 0xF0) | kNhCommon);
  r.packet.insert(r.packet.end(), s.payload.begin(), s.payload.end());
  GnBtpPacket gn;
  try {
    gn = ParseGnBtp(r.packet.data(), r.packet.size());
  } catch (const GnError& e) {
    return Reject(SecurityReject::kMalformed, std::string("signed payload: ") + e.what());
  }
  const uint64_t port_psid = PsidOfPort(gn.destination_port);
  if (port_psid != 0 && port_psid != s.header.psid)
    return Reject(SecurityReject::kPsidMismatch, "psid " + std::to_string(s.header.psid) +
                                                     " on BTP port " +
                                                     std::to_string(gn.destination_port));
  if (!s.header.generation_time)
    return Reject(SecurityReject::kNoGenerationTime, "headerInfo has no generationTime");
  const int64_t gen32 = static_cast<int64_t>(*s.header.generation_time / 1000000);

  // The signer's certificate: learnt / trusted, or carried here (chain checked).
  const Certificate* cert = nullptr;
  bool learn = false;
  HashedId8 id{};
  if (s.signer == SignedData::Signer::kDigest) {
    id = s.signer_digest;
    cert = trust_.Find(id);
    if (!cert)
      return Reject(SecurityReject::kUnknownSigner,
                    "digest " + Hex(s.signer_digest) + " of a certificate not seen yet");
  } else if (s.signer == SignedData::Signer::kCertificate) {
    const Certificate& c = s.signer_certificates.front();
    id = HashedId8Of(c.encoding);
    cert = trust_.Find(id);
    if (!cert) {
      std::string why;
      const ChainStatus cs = trust_.CheckChain(c, gen32, &why);
      if (cs == ChainStatus::kExpired || cs == ChainStatus::kNotYetValid)
        return Reject(SecurityReject::kCertificateExpired, why);
      if (cs != ChainStatus::kOk)
        return Reject(SecurityReject::kUntrustedChain,
                      std::string(ChainStatusName(cs)) + ": " + why);
      cert = &c;
      learn = true;
    }
  } else {
    return Reject(SecurityReject::kUntrustedChain, "self-signed message");
  }
  if (!cert->Permission(s.header.psid))
    return Reject(SecurityReject::kNotPermitted,
                  "the certificate has no permission for ITS-AID " + std::to_string(s.header.psid));
  if (gen32 < cert->start_time32 || gen32 >= cert->EndTime32())
    return Reject(SecurityReject::kCertificateExpired,
                  "generated " + Time32ToIso(gen32) + ", certificate valid " +
                      Time32ToIso(cert->start_time32) + " .. " + Time32ToIso(cert->EndTime32()));
  if (cert->region) {
    TwoDLocation where;
    if (s.header.generation_location) {
      where.latitude = s.header.generation_location->latitude;
      where.longitude = s.header.generation_location->longitude;
    } else {
      where.latitude = gn.source_position.latitude;
      where.longitude = gn.source_position.longitude;
    }
    if (!RegionContains(*cert->region, where))
      return Reject(SecurityReject::kOutsideRegion, "generated outside the certificate's region");
  }
  // A known certificate's key is decompressed once (TrustStore::Key); a new one's only here.
  const Bytes input = SignatureInput(s.tbs_encoding, &cert->encoding);
  const bool ok = learn ? VerifyP256(cert->verification_key, input, s.signature) : [&] {
    const auto key = trust_.Key(id);
    return key && key->Verify(input, s.signature);
  }();
  if (!ok) return Reject(SecurityReject::kBadSignature, "signature does not verify");
  if (learn) {
    trust_.Learn(*cert);
    ++stats_.certificates_learnt;
  }
  ++stats_.verified;
  return r;
}

}  // namespace p2cws::v2x::sec
