// Fuzz entry points for the IEEE 1609.2 / TS 103 097 parsers (v2x/security), shared by the
// libFuzzer targets (tools/fuzz.sh: certificate, secured_data) and the corpus replay in the
// normal suite (test_fuzz_security_corpus.cpp). Never a crash, hang or out-of-bounds read; a
// violated property aborts:
//   * a parsed certificate's `encoding` is exactly the input, its tbs a slice of it, and
//     parsing that encoding again gives the same certificate octets; what the writer can
//     express re-encodes to bytes that parse and re-encode identically;
//   * a parsed Ieee1609Dot2Data's ToBeSignedData is a slice of the input; re-encoding its
//     payload and header parses back to the same payload, psid and times; the verifier of
//     received packets (no trusted root: nothing may verify) answers with a reason, never
//     accepts.
#pragma once

#include <cstddef>
#include <cstdint>

namespace p2cws::v2x::fuzz {

void FuzzCertificate(const uint8_t* data, size_t size);  // ParseCertificate
void FuzzSecuredData(const uint8_t* data, size_t size);  // ParseSignedData + SecuredReceiver

}  // namespace p2cws::v2x::fuzz
