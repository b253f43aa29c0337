#include "fuzz_security_entries.h"

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "v2x/security/coer.h"
#include "v2x/security/ieee1609.h"
#include "v2x/security/secured.h"

namespace p2cws::v2x::fuzz {

namespace {
void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz property violated: %s\n", what);
    std::abort();
  }
}
bool Within(const std::vector<uint8_t>& part, const uint8_t* data, size_t size) {
  if (part.size() > size) return false;
  for (size_t off = 0; off + part.size() <= size; ++off)
    if (std::equal(part.begin(), part.end(), data + off)) return true;
  return false;
}
}  // namespace

void FuzzCertificate(const uint8_t* data, size_t size) {
  sec::Certificate c;
  try {
    c = sec::ParseCertificate(data, size);
  } catch (const sec::CoerError&) {
    return;
  }
  Check(c.encoding == std::vector<uint8_t>(data, data + size), "encoding is the input");
  Check(Within(c.tbs_encoding, data, size), "tbs is a slice of the input");
  const sec::Certificate again = sec::ParseCertificate(c.encoding);
  Check(again.encoding == c.encoding && again.tbs_encoding == c.tbs_encoding,
        "parsing the encoding again gives the same octets");
  std::vector<uint8_t> re;
  try {
    re = sec::EncodeCertificate(c);  // what our profile can express (e.g. circular regions)
  } catch (const sec::CoerError&) {
    return;
  }
  const sec::Certificate back = sec::ParseCertificate(re);
  Check(sec::EncodeCertificate(back) == re, "re-encoding is stable");
  Check(back.app_permissions.size() == c.app_permissions.size(), "permissions survive");
  Check(back.verification_key.x == c.verification_key.x, "key survives");
}

namespace {
void SignedDataProperties(const uint8_t* data, size_t size) {
  try {
    const sec::SignedData s = sec::ParseSignedData(data, size);
    Check(Within(s.tbs_encoding, data, size), "tbs is a slice of the input");
    const std::vector<uint8_t> tbs = sec::EncodeToBeSignedData(s.payload, s.header);
    const std::vector<uint8_t> re = sec::EncodeSignedData(tbs, sec::SignedData::Signer::kDigest,
                                                          s.signer_digest, {}, s.signature);
    const sec::SignedData back = sec::ParseSignedData(re.data(), re.size());
    Check(back.payload == s.payload && back.header.psid == s.header.psid &&
              back.header.generation_time == s.header.generation_time &&
              back.header.expiry_time == s.header.expiry_time,
          "payload and header survive re-encoding");
  } catch (const sec::CoerError&) {
  }
}
}  // namespace

void FuzzSecuredData(const uint8_t* data, size_t size) {
  // As an Ieee1609Dot2Data, and as a GN secured packet (after the 4-octet basic header).
  SignedDataProperties(data, size);
  if (size > 4) SignedDataProperties(data + 4, size - 4);
  // The receive path on the input as a GN packet (basic header first), one receiver across
  // inputs like the service. With no trusted certificate nothing can verify.
  static sec::SecuredReceiver rx({}, sec::SecuredReceiverConfig{true, 8});
  const auto r = rx.Receive(data, size, 1780272000000000);
  Check(r.reject != sec::SecurityReject::kNone, "nothing verifies without a trusted root");
  Check(rx.trust().cached() <= 8, "certificate cache bounded");
}

}  // namespace p2cws::v2x::fuzz
