// MAPEM / SPATEM in over UDP (service/signal_input.h): one socket carrying both (the BTP port
// tells them apart), the latest state per signal group kept, malformed datagrams counted on the
// metrics text by reason.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "../v2x/mapem_samples.h"
#include "core/system.h"
#include "service/signal_input.h"
#include "v2x/geonet.h"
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

}  // namespace
}  // namespace p2cws::service
