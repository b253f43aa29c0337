// /metrics text of the signature check on received V2X packets (service/metrics.h): one counter
// per outcome and one per reject reason, with the names docs/V2X.md lists.
#include <gtest/gtest.h>

#include "service/metrics.h"
#include "v2x/security/secured.h"

namespace p2cws::service {
namespace {

TEST(SecurityMetrics, EveryOutcomeAndReason) {
  v2x::sec::SecurityStats s;
  s.verified = 12;
  s.unsigned_passed = 3;
  s.certificates_learnt = 2;
  s.rejected[static_cast<size_t>(v2x::sec::SecurityReject::kBadSignature)] = 4;
  s.rejected[static_cast<size_t>(v2x::sec::SecurityReject::kUnsigned)] = 1;
  const std::string t = SecurityMetricsText(s);
  EXPECT_NE(t.find("# TYPE p2cws_v2x_security_total counter\n"), std::string::npos) << t;
  EXPECT_NE(t.find("p2cws_v2x_security_total{outcome=\"verified\"} 12\n"), std::string::npos);
  EXPECT_NE(t.find("p2cws_v2x_security_total{outcome=\"unsigned_passed\"} 3\n"), std::string::npos);
  EXPECT_NE(t.find("p2cws_v2x_security_rejected_total{reason=\"bad_signature\"} 4\n"),
            std::string::npos);
  EXPECT_NE(t.find("p2cws_v2x_security_rejected_total{reason=\"unsigned\"} 1\n"),
            std::string::npos);
  for (const char* r :
       {"malformed", "unsupported", "unknown_signer", "untrusted_chain", "certificate_expired",
        "outside_region", "not_permitted", "psid_mismatch", "no_generation_time"})
    EXPECT_NE(t.find(std::string("{reason=\"") + r + "\"} 0\n"), std::string::npos) << r;
  EXPECT_EQ(t.find("reason=\"none\""), std::string::npos);  // kNone is not a reject
}

}  // namespace
}  // namespace p2cws::service
