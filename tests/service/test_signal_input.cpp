// MAPEM / SPATEM in over UDP (service/signal_input.h): one socket carrying both (the BTP port
// tells them apart), the latest state per signal group kept, malformed datagrams counted on the
// metrics text by reason.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "../v2x/mapem_samples.h"
#include "core/error.h"
#include "core/system.h"
#include "service/signal_input.h"
#include "v2x/geonet.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"
#include "v2x/udp.h"

namespace p2cws::service {
namespace {

std::vector<uint8_t> Framed(uint16_t port, const std::vector<uint8_t>& pdu) {
  return v2x::BuildShbBtpB(v2x::GnConfig{}, {}, 1, port, pdu, v2x::kTrafficClassMapSpat, 1000);
}

TEST(SignalInput, OnePortCarriesMapemAndSpatemAndCountsTheBadOnes) {
  // Port 0 twice: one socket on a free port.
  SignalInput in("127.0.0.1", 0, 0);
  ASSERT_TRUE(in.Ports().empty());  // 0 = off
  in.Stop();

  // Find a free port by binding one, then hand it to the input for both messages.
  uint16_t port = 0;
  { port = v2x::UdpReceiver("127.0.0.1", 0).port(); }
  SignalInput rx("127.0.0.1", port, port);
  ASSERT_EQ(rx.Ports().size(), 1u);
  v2x::UdpSender tx("127.0.0.1", port);
  v2x::Spatem s = v2x::testing::SampleSpatem();
  s.spat.intersections[0].moy.reset();  // no SPAT clock: no freshness check against ours
  tx.Send(Framed(v2x::kBtpPortMapem, v2x::EncodeMapem(v2x::testing::SampleIntersectionMapem())));
  tx.Send(Framed(v2x::kBtpPortSpatem, v2x::EncodeSpatem(s)));
  tx.Send(Framed(v2x::kBtpPortSpatem, {0x02, 0x04}));  // truncated SPATEM
  tx.Send(Framed(v2x::kBtpPortCam, v2x::EncodeSpatem(s)));
  for (int i = 0; i < 100 && rx.Stats().received < 4; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const v2x::SignalReceiverStats st = rx.Stats();
  EXPECT_EQ(st.received, 4);
  EXPECT_EQ(st.mapem_accepted, 1);
  EXPECT_EQ(st.spatem_accepted, 1);
  ASSERT_TRUE(rx.LatestMap().has_value());
  const std::vector<v2x::SignalGroupState> g = rx.Latest();
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].state, "green");
  EXPECT_EQ(g[1].state, "red");
  const std::string m = rx.MetricsText();
  EXPECT_NE(m.find("p2cws_mapem_spatem_total{outcome=\"rejected\"} 2"), std::string::npos) << m;
  EXPECT_NE(m.find("p2cws_mapem_spatem_rejected_total{reason=\"truncated\"} 1"), std::string::npos)
      << m;
  EXPECT_NE(m.find("p2cws_mapem_spatem_rejected_total{reason=\"not_mapem_spatem_port\"} 1"),
            std::string::npos)
      << m;
}

uint16_t FreePort() { return v2x::UdpReceiver("127.0.0.1", 0).port(); }

// Waits until `rx` has received `n` datagrams (2 s at most).
void WaitReceived(const SignalInput& rx, int64_t n) {
  for (int i = 0; i < 100 && rx.Stats().received < n; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

// What the warning engine reads: the states of the configured intersection, "unknown" ones left
// out, likelyTime (else minEndTime) as next_change_us on the UNIX clock, nothing older than
// max_age_s.
TEST(SignalInput, EngineReadsTheFreshStatesOfItsIntersection) {
  const uint16_t port = FreePort();
  SignalInputConfig sc;
  sc.intersection_id = 12;
  sc.max_age_s = 2.5;
  SignalInput rx("127.0.0.1", port, port, nullptr, sc);
  v2x::UdpSender tx("127.0.0.1", port);
  // TimeMarks: tenths of a second within the hour. Group 1 likely ends 5 s from now, group 2 has
  // only a minEndTime 8 s from now.
  const int64_t now_us = core::UnixMicros();
  const int in_hour = static_cast<int>((now_us / 100000) % 36000);
  v2x::Spatem s = v2x::testing::SampleSpatem();
  v2x::IntersectionState& is = s.spat.intersections[0];
  is.moy.reset();
  is.states[0].events[0].timing->min_end_time = (in_hour + 30) % 36000;
  is.states[0].events[0].timing->max_end_time = (in_hour + 80) % 36000;
  is.states[0].events[0].timing->likely_time = (in_hour + 50) % 36000;
  is.states[1].events[0].timing->min_end_time = (in_hour + 80) % 36000;
  v2x::MovementState dark;
  dark.signal_group = 5;
  dark.events = {{v2x::MovementPhaseState::kDark, std::nullopt}};
  is.states.push_back(dark);
  // A second intersection with group 1 red: not this site's.
  v2x::IntersectionState other = is;
  other.id = {std::nullopt, 13};
  other.states = {is.states[1]};
  other.states[0].signal_group = 1;
  s.spat.intersections.push_back(other);
  tx.Send(Framed(v2x::kBtpPortSpatem, v2x::EncodeSpatem(s)));
  WaitReceived(rx, 1);
  ASSERT_EQ(rx.Stats().spatem_accepted, 1);
  ASSERT_EQ(rx.Latest().size(), 6u);  // 5 groups of 12, 1 of 13

  const double t_s = static_cast<double>(core::UnixMicros()) / 1e6;
  const std::map<int, warn::SignalInput> st = rx.StatesAt(t_s);
  ASSERT_EQ(st.size(), 4u);                              // groups 1-4; the dark group 5 is unknown
  EXPECT_EQ(st.at(1).state, warn::SignalState::kGreen);  // intersection 12's, not 13's red
  EXPECT_EQ(st.at(2).state, warn::SignalState::kRed);
  EXPECT_EQ(st.at(3).state, warn::SignalState::kRed);
  EXPECT_EQ(st.at(4).state, warn::SignalState::kAmber);  // permissive clearance
  ASSERT_TRUE(st.at(1).next_change_us.has_value());
  EXPECT_NEAR(static_cast<double>(*st.at(1).next_change_us) * 1e-6, t_s + 5.0, 0.3);
  ASSERT_TRUE(st.at(2).next_change_us.has_value());  // minEndTime when no likelyTime
  EXPECT_NEAR(static_cast<double>(*st.at(2).next_change_us) * 1e-6, t_s + 8.0, 0.3);
  EXPECT_FALSE(st.at(3).next_change_us.has_value());
  // 3 s later with no new SPATEM: every state is stale, the engine gets none.
  EXPECT_TRUE(rx.StatesAt(t_s + 3.0).empty());
}

// With security: only SPATEMs signed by an AT that holds ITS-AID 137 (a traffic-light
// controller's) reach the decoder; an unsigned one and one signed by the road-side unit's own AT
// (36, 37, 639) are refused and counted by reason.
TEST(SignalInput, SignedSpatemsAreVerifiedAndTheOthersRefused) {
  namespace sec = v2x::sec;
  const std::string dir = ::testing::TempDir() + "/p2cws-signal-sec-" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  sec::TestPkiOptions rsu, tlc;
  rsu.out_dir = dir + "/rsu";
  tlc.out_dir = dir + "/tlc";
  tlc.at_its_aids = sec::ParseItsAids("137,138");
  sec::CreateTestPki(rsu);
  sec::CreateTestPki(tlc);
  const int64_t now_us = core::UnixMicros();
  auto rsu_cred = std::make_shared<const sec::Credentials>(
      sec::Credentials::Load(sec::SecurityFilesInDir(rsu.out_dir), now_us));
  auto tlc_cred = std::make_shared<const sec::Credentials>(sec::Credentials::Load(
      sec::SecurityFilesInDir(tlc.out_dir), now_us, {sec::kPsidSpatem, sec::kPsidMapem}));
  std::vector<sec::Certificate> trust = rsu_cred->trust;
  trust.insert(trust.end(), tlc_cred->trust.begin(), tlc_cred->trust.end());

  const uint16_t port = FreePort();
  SignalInput rx("127.0.0.1", port, port,
                 std::make_unique<sec::SecuredReceiver>(trust, sec::SecuredReceiverConfig{}));
  ASSERT_TRUE(rx.secured());
  v2x::UdpSender tx("127.0.0.1", port);
  v2x::Spatem s = v2x::testing::SampleSpatem();
  s.spat.intersections[0].moy.reset();
  const std::vector<uint8_t> spatem = Framed(v2x::kBtpPortSpatem, v2x::EncodeSpatem(s));
  const std::vector<uint8_t> mapem =
      Framed(v2x::kBtpPortMapem, v2x::EncodeMapem(v2x::testing::SampleIntersectionMapem()));
  sec::Its1609Signer tlc_signer(tlc_cred, {}), rsu_signer(rsu_cred, {});
  tx.Send(tlc_signer.Secure(v2x::PacketSigner::Message::kMapem, core::UnixMicros(), mapem));
  tx.Send(tlc_signer.Secure(v2x::PacketSigner::Message::kSpatem, core::UnixMicros(), spatem));
  tx.Send(spatem);  // unsigned
  tx.Send(rsu_signer.Secure(v2x::PacketSigner::Message::kSpatem, core::UnixMicros(), spatem));
  // A SPATEM signed as a MAPEM (psid 138 on BTP port 2004).
  tx.Send(tlc_signer.Secure(v2x::PacketSigner::Message::kMapem, core::UnixMicros(), spatem));
  for (int i = 0; i < 100; ++i) {
    const sec::SecurityStats ss = rx.SecurityStats();
    int64_t n = ss.verified;
    for (int64_t r : ss.rejected) n += r;
    if (n >= 5) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const sec::SecurityStats ss = rx.SecurityStats();
  EXPECT_EQ(ss.verified, 2);
  EXPECT_EQ(ss.rejected[static_cast<size_t>(sec::SecurityReject::kUnsigned)], 1);
  EXPECT_EQ(ss.rejected[static_cast<size_t>(sec::SecurityReject::kNotPermitted)], 1);
  EXPECT_EQ(ss.rejected[static_cast<size_t>(sec::SecurityReject::kPsidMismatch)], 1);
  const v2x::SignalReceiverStats st = rx.Stats();
  EXPECT_EQ(st.received, 2);  // only the verified two reached the decoder
  EXPECT_EQ(st.mapem_accepted, 1);
  EXPECT_EQ(st.spatem_accepted, 1);
  const std::string m = rx.MetricsText();
  EXPECT_NE(m.find("p2cws_mapem_spatem_security_total{outcome=\"verified\"} 2"), std::string::npos)
      << m;
  EXPECT_NE(m.find("p2cws_mapem_spatem_security_rejected_total{reason=\"not_permitted\"} 1"),
            std::string::npos)
      << m;
  std::filesystem::remove_all(dir);
}

TEST(PkiItsAids, ParsedAndChecked) {
  EXPECT_EQ(v2x::sec::ParseItsAids("137,138"), (std::vector<uint64_t>{137, 138}));
  EXPECT_EQ(v2x::sec::ParseItsAids("36,37,639"), (std::vector<uint64_t>{36, 37, 639}));
  for (const char* bad : {"", "36,,37", "36,x", "40", "36,36", "137 ,138x"}) {
    EXPECT_THROW(v2x::sec::ParseItsAids(bad), core::Error) << bad;
  }
}

}  // namespace
}  // namespace p2cws::service
