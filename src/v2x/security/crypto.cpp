#include "v2x/security/crypto.h"

#include <fcntl.h>
#include <openssl/bn.h>
#include <openssl/core_names.h>
#include <openssl/ec.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/param_build.h>
#include <openssl/pem.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "core/error.h"

namespace p2cws::v2x::sec {

namespace {

std::string OpensslError(const std::string& what) {
  const unsigned long e = ERR_get_error();
  char buf[256] = "unknown error";
  if (e != 0) ERR_error_string_n(e, buf, sizeof buf);
  ERR_clear_error();
  return what + ": " + buf;
}

struct BnFree {
  void operator()(BIGNUM* b) const { BN_free(b); }
};
struct MdCtxFree {
  void operator()(EVP_MD_CTX* c) const { EVP_MD_CTX_free(c); }
};
struct PkeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
struct SigFree {
  void operator()(ECDSA_SIG* s) const { ECDSA_SIG_free(s); }
};

void BnTo32(const BIGNUM* bn, uint8_t* out) {
  if (BN_bn2binpad(bn, out, 32) != 32) throw core::Error("ECDSA: integer longer than 32 octets");
}

// An EVP_PKEY holding only a P-256 public key (octets: SEC1 02/03/04 || x [|| y]).
std::unique_ptr<EVP_PKEY, PkeyFree> PublicKeyFromPoint(const EccP256Point& p) {
  Bytes sec1;
  if (p.form == 2 || p.form == 3) {
    sec1.push_back(static_cast<uint8_t>(p.form));
    sec1.insert(sec1.end(), p.x.begin(), p.x.end());
  } else if (p.form == 4) {
    sec1.push_back(4);
    sec1.insert(sec1.end(), p.x.begin(), p.x.end());
    sec1.insert(sec1.end(), p.y.begin(), p.y.end());
  } else {
    return nullptr;
  }
  OSSL_PARAM_BLD* bld = OSSL_PARAM_BLD_new();
  if (!bld) return nullptr;
  OSSL_PARAM_BLD_push_utf8_string(bld, OSSL_PKEY_PARAM_GROUP_NAME, "prime256v1", 0);
  OSSL_PARAM_BLD_push_octet_string(bld, OSSL_PKEY_PARAM_PUB_KEY, sec1.data(), sec1.size());
  OSSL_PARAM* params = OSSL_PARAM_BLD_to_param(bld);
  OSSL_PARAM_BLD_free(bld);
  if (!params) return nullptr;
  EVP_PKEY_CTX* ctx = EVP_PKEY_CTX_new_from_name(nullptr, "EC", nullptr);
  EVP_PKEY* key = nullptr;
  if (!ctx || EVP_PKEY_fromdata_init(ctx) <= 0 ||
      EVP_PKEY_fromdata(ctx, &key, EVP_PKEY_PUBLIC_KEY, params) <= 0)
    key = nullptr;
  EVP_PKEY_CTX_free(ctx);
  OSSL_PARAM_free(params);
  ERR_clear_error();
  return std::unique_ptr<EVP_PKEY, PkeyFree>(key);
}

}  // namespace

std::array<uint8_t, 32> Sha256(const uint8_t* data, size_t size) {
  std::array<uint8_t, 32> out{};
  unsigned int n = 0;
  if (EVP_Digest(data, size, out.data(), &n, EVP_sha256(), nullptr) != 1 || n != 32)
    throw core::Error(OpensslError("SHA-256"));
  return out;
}

HashedId8 HashedId8Of(const Bytes& cert) {
  const auto h = Sha256(cert);
  HashedId8 id{};
  std::copy(h.end() - 8, h.end(), id.begin());
  return id;
}

std::string Hex(const uint8_t* p, size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; ++i) {
    s.push_back(digits[p[i] >> 4]);
    s.push_back(digits[p[i] & 15]);
  }
  return s;
}

Bytes SignatureInput(const Bytes& tbs, const Bytes* signer) {
  const auto a = Sha256(tbs);
  const auto b = signer ? Sha256(*signer) : Sha256(nullptr, 0);
  Bytes in(64);
  std::copy(a.begin(), a.end(), in.begin());
  std::copy(b.begin(), b.end(), in.begin() + 32);
  return in;
}

P256Key::~P256Key() { EVP_PKEY_free(pkey_); }

P256Key& P256Key::operator=(P256Key&& o) noexcept {
  if (this != &o) {
    EVP_PKEY_free(pkey_);
    pkey_ = o.pkey_;
    o.pkey_ = nullptr;
  }
  return *this;
}

P256Key P256Key::Generate() {
  EVP_PKEY* k = EVP_EC_gen("prime256v1");
  if (!k) throw core::Error(OpensslError("generating a P-256 key"));
  return P256Key(k);
}

P256Key P256Key::LoadPem(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw core::Error(path + ": cannot open the key file: " + std::strerror(errno));
  EVP_PKEY* k = PEM_read_PrivateKey(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  if (!k) {
    ERR_clear_error();
    throw core::Error(path + ": not a PEM private key (expected PKCS#8 \"BEGIN PRIVATE KEY\")");
  }
  P256Key key(k);
  char group[64] = "";
  size_t len = 0;
  if (!EVP_PKEY_is_a(k, "EC") ||
      EVP_PKEY_get_utf8_string_param(k, OSSL_PKEY_PARAM_GROUP_NAME, group, sizeof group, &len) !=
          1 ||
      std::strcmp(group, "prime256v1") != 0) {
    ERR_clear_error();
    throw core::Error(path + ": not an ECDSA NIST P-256 key" +
                      (group[0] ? std::string(" (curve ") + group + ")" : std::string()));
  }
  return key;
}

void P256Key::SavePem(const std::string& path) const {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw core::Error(path + ": cannot create the key file: " + std::strerror(errno));
  if (::fchmod(fd, 0600) != 0) {
    ::close(fd);
    throw core::Error(path + ": cannot set mode 0600: " + std::strerror(errno));
  }
  FILE* f = ::fdopen(fd, "wb");
  if (!f) {
    ::close(fd);
    throw core::Error(path + ": cannot write the key file");
  }
  const bool ok = PEM_write_PrivateKey(f, pkey_, nullptr, nullptr, 0, nullptr, nullptr) == 1;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw core::Error(OpensslError(path + ": writing the key failed"));
}

EccP256Point P256Key::PublicPoint() const {
  BIGNUM* x = nullptr;
  BIGNUM* y = nullptr;
  if (EVP_PKEY_get_bn_param(pkey_, OSSL_PKEY_PARAM_EC_PUB_X, &x) != 1 ||
      EVP_PKEY_get_bn_param(pkey_, OSSL_PKEY_PARAM_EC_PUB_Y, &y) != 1) {
    BN_free(x);
    BN_free(y);
    throw core::Error(OpensslError("reading the public key"));
  }
  std::unique_ptr<BIGNUM, BnFree> xo(x), yo(y);
  EccP256Point p;
  p.form = BN_is_odd(y) ? 3 : 2;
  BnTo32(x, p.x.data());
  return p;
}

EcdsaP256Signature P256Key::Sign(const Bytes& input) const {
  std::unique_ptr<EVP_MD_CTX, MdCtxFree> ctx(EVP_MD_CTX_new());
  size_t len = 0;
  if (!ctx || EVP_DigestSignInit(ctx.get(), nullptr, EVP_sha256(), nullptr, pkey_) != 1 ||
      EVP_DigestSign(ctx.get(), nullptr, &len, input.data(), input.size()) != 1)
    throw core::Error(OpensslError("ECDSA sign"));
  Bytes der(len);
  if (EVP_DigestSign(ctx.get(), der.data(), &len, input.data(), input.size()) != 1)
    throw core::Error(OpensslError("ECDSA sign"));
  const unsigned char* p = der.data();
  std::unique_ptr<ECDSA_SIG, SigFree> sig(d2i_ECDSA_SIG(nullptr, &p, static_cast<long>(len)));
  if (!sig) throw core::Error(OpensslError("ECDSA signature (DER)"));
  EcdsaP256Signature out;
  out.r.form = 0;  // x-only
  BnTo32(ECDSA_SIG_get0_r(sig.get()), out.r.x.data());
  BnTo32(ECDSA_SIG_get0_s(sig.get()), out.s.data());
  return out;
}

std::shared_ptr<const P256PublicKey> P256PublicKey::FromPoint(const EccP256Point& point) {
  auto k = PublicKeyFromPoint(point);
  if (!k) return nullptr;
  return std::shared_ptr<const P256PublicKey>(new P256PublicKey(k.release()));
}

P256PublicKey::~P256PublicKey() { EVP_PKEY_free(pkey_); }

bool P256PublicKey::Verify(const Bytes& input, const EcdsaP256Signature& sig) const {
  if (sig.r.form != 0 && sig.r.form != 2 && sig.r.form != 3) return false;
  std::unique_ptr<ECDSA_SIG, SigFree> s(ECDSA_SIG_new());
  BIGNUM* r = BN_bin2bn(sig.r.x.data(), 32, nullptr);
  BIGNUM* sv = BN_bin2bn(sig.s.data(), 32, nullptr);
  if (!s || !r || !sv || ECDSA_SIG_set0(s.get(), r, sv) != 1) {
    BN_free(r);
    BN_free(sv);
    return false;
  }
  unsigned char* der = nullptr;
  const int der_len = i2d_ECDSA_SIG(s.get(), &der);
  if (der_len <= 0) return false;
  std::unique_ptr<EVP_MD_CTX, MdCtxFree> ctx(EVP_MD_CTX_new());
  const bool ok =
      ctx && EVP_DigestVerifyInit(ctx.get(), nullptr, EVP_sha256(), nullptr, pkey_) == 1 &&
      EVP_DigestVerify(ctx.get(), der, static_cast<size_t>(der_len), input.data(), input.size()) ==
          1;
  OPENSSL_free(der);
  ERR_clear_error();
  return ok;
}

bool VerifyP256(const EccP256Point& key, const Bytes& input, const EcdsaP256Signature& sig) {
  const auto k = P256PublicKey::FromPoint(key);
  return k && k->Verify(input, sig);
}

}  // namespace p2cws::v2x::sec
