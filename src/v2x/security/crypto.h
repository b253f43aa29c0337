// ECDSA NIST P-256 / SHA-256 with OpenSSL 3 (libcrypto), in the forms IEEE 1609.2 needs: keys
// as PEM PKCS#8 files, public keys as EccP256CurvePoints, signatures as (r, s) octet pairs.
//
//   P256Key key = P256Key::Generate();
//   key.SavePem("pki/at.key");                       // mode 0600
//   EcdsaP256Signature sig = key.Sign(SignatureInput(tbs, &at_cert_coer));
//   bool ok = VerifyP256(cert.verification_key, SignatureInput(tbs, &at_cert_coer), sig);
//
// Errors: core::Error naming the file (unreadable, not PEM, not an EC P-256 key) or the OpenSSL
// call that failed. The private key never appears in a message.
#pragma once

#include <memory>
#include <string>

#include "v2x/security/ieee1609.h"

using EVP_PKEY = struct evp_pkey_st;

namespace p2cws::v2x::sec {

std::array<uint8_t, 32> Sha256(const uint8_t* data, size_t size);
inline std::array<uint8_t, 32> Sha256(const Bytes& b) { return Sha256(b.data(), b.size()); }
// Low-order 8 octets of SHA-256(certificate COER).
HashedId8 HashedId8Of(const Bytes& certificate_coer);
std::string Hex(const uint8_t* p, size_t n);
inline std::string Hex(const HashedId8& h) { return Hex(h.data(), h.size()); }

// What ECDSA signs (and hashes once more with SHA-256): SHA-256(tbs) || SHA-256(signer), the
// signer's certificate COER, or the empty string (nullptr) for a self-signed certificate.
Bytes SignatureInput(const Bytes& tbs, const Bytes* signer_certificate);

class P256Key {
 public:
  P256Key() = default;
  ~P256Key();
  P256Key(P256Key&& o) noexcept : pkey_(o.pkey_) { o.pkey_ = nullptr; }
  P256Key& operator=(P256Key&& o) noexcept;
  P256Key(const P256Key&) = delete;
  P256Key& operator=(const P256Key&) = delete;

  static P256Key Generate();
  static P256Key LoadPem(const std::string& path);
  // PEM PKCS#8, unencrypted, created with mode 0600 (an existing file is replaced).
  void SavePem(const std::string& path) const;

  EccP256Point PublicPoint() const;                   // compressed-y-0 / compressed-y-1
  EcdsaP256Signature Sign(const Bytes& input) const;  // ECDSA-SHA256(input), r x-only
  bool valid() const { return pkey_ != nullptr; }

 private:
  explicit P256Key(EVP_PKEY* k) : pkey_(k) {}
  EVP_PKEY* pkey_ = nullptr;
};

// A P-256 public key ready for verification (the curve point decompressed and checked once):
// what the verifier keeps per learnt certificate.
class P256PublicKey {
 public:
  // nullptr for a point not on the curve or an unsupported form (x-only, fill).
  static std::shared_ptr<const P256PublicKey> FromPoint(const EccP256Point& point);
  ~P256PublicKey();
  P256PublicKey(const P256PublicKey&) = delete;
  P256PublicKey& operator=(const P256PublicKey&) = delete;
  // ECDSA-SHA256 verification of `input`.
  bool Verify(const Bytes& input, const EcdsaP256Signature& sig) const;

 private:
  explicit P256PublicKey(EVP_PKEY* k) : pkey_(k) {}
  EVP_PKEY* pkey_;
};

// ECDSA-SHA256 verification of `input` against an EccP256CurvePoint public key. False for a
// wrong signature, a point not on the curve or an unsupported form.
bool VerifyP256(const EccP256Point& key, const Bytes& input, const EcdsaP256Signature& sig);

}  // namespace p2cws::v2x::sec
