// CAM reception: good CAMs become vehicle reports in site metres; truncated, oversized,
// wrong-version, malformed, stale, implausible and flooding CAMs are rejected and counted by
// reason, and the receiver keeps accepting good CAMs afterwards.
#include <gtest/gtest.h>

#include <cmath>

#include "v2x/cam_receiver.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using testing::CamDatagram;
using testing::kTestEpochUs;
using testing::PassengerCarCam;
using testing::TestSiteOrigin;

constexpr int64_t kMs = 1000;

class CamReceiverTest : public ::testing::Test {
 protected:
  CamReceiverTest() : site_(TestSiteOrigin()), rx_(CamReceiverConfig{}, TestSiteOrigin()) {}

  // A car at site position (x, y) metres.
  Cam CarAt(uint32_t id, int64_t gen_us, double x, double y, int speed_cm_s, int heading) {
    const core::GeoPosition g = site_.ToGeo({x, y});
    return PassengerCarCam(id, gen_us, static_cast<int32_t>(std::lround(g.lat_deg * 1e7)),
                           static_cast<int32_t>(std::lround(g.lon_deg * 1e7)), speed_cm_s, heading);
  }
  CamReceiver::Result Send(const Cam& cam, int64_t gen_us, int64_t now_us) {
    const std::vector<uint8_t> d = CamDatagram(cam, gen_us);
    return rx_.Receive(d.data(), d.size(), now_us);
  }
  CamReceiver::Result SendBytes(const std::vector<uint8_t>& d, int64_t now_us) {
    return rx_.Receive(d.data(), d.size(), now_us);
  }
  int64_t Count(CamRejectReason r) const { return rx_.stats().rejected[static_cast<size_t>(r)]; }

  core::LocalTangentPlane site_;
  CamReceiver rx_;
};

// A GN packet whose CAM payload is replaced, with the GN payload length fixed up.
std::vector<uint8_t> WithPayload(std::vector<uint8_t> pkt, const std::vector<uint8_t>& cam) {
  pkt.resize(kGnShbBtpHeaderBytes);
  pkt.insert(pkt.end(), cam.begin(), cam.end());
  const size_t pl = 4 + cam.size();
  pkt[8] = static_cast<uint8_t>(pl >> 8);
  pkt[9] = static_cast<uint8_t>(pl);
  return pkt;
}

TEST_F(CamReceiverTest, GoodCamBecomesAVehicleReport) {
  const int64_t gen = kTestEpochUs;
  const CamReceiver::Result r = Send(CarAt(1001, gen, 30.0, -12.0, 1389, 900), gen, gen + 20 * kMs);
  ASSERT_TRUE(r.report.has_value()) << r.detail;
  const VehicleReport& v = *r.report;
  EXPECT_EQ(v.station_id, 1001u);
  EXPECT_EQ(v.station_type, kStationPassengerCar);
  EXPECT_EQ(v.t_us, gen);  // generationDeltaTime resolved back to the generation instant
  EXPECT_EQ(v.received_us, gen + 20 * kMs);
  // 0.1 micro-degree wire resolution is ~1 cm.
  EXPECT_NEAR(v.position_m.x, 30.0, 0.02);
  EXPECT_NEAR(v.position_m.y, -12.0, 0.02);
  EXPECT_DOUBLE_EQ(v.speed_mps, 13.89);
  EXPECT_DOUBLE_EQ(v.heading_compass_deg, 90.0);
  EXPECT_NEAR(v.velocity_mps.x, 13.89, 1e-9);  // heading 90 = east = +x
  EXPECT_NEAR(v.velocity_mps.y, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(v.length_m, 4.5);
  EXPECT_DOUBLE_EQ(v.width_m, 1.8);
  EXPECT_DOUBLE_EQ(v.position_confidence_m, 2.5);
  EXPECT_EQ(rx_.stats().accepted, 1);
  EXPECT_EQ(rx_.Active().size(), 1u);
}

TEST_F(CamReceiverTest, TenHertzDriveIsAllAccepted) {
  // 50 km/h eastwards for 3 s, one CAM every 100 ms, received 5 ms after generation.
  for (int k = 0; k < 30; ++k) {
    const int64_t gen = kTestEpochUs + k * 100 * kMs;
    const auto r = Send(CarAt(7, gen, -40.0 + 1.389 * k, 2.0, 1389, 900), gen, gen + 5 * kMs);
    ASSERT_TRUE(r.report.has_value()) << k << ": " << r.detail;
  }
  EXPECT_EQ(rx_.stats().accepted, 30);
  EXPECT_EQ(rx_.stats().rejected_total(), 0);
}

TEST_F(CamReceiverTest, MalformedDatagramsAreRejectedByReason) {
  const int64_t gen = kTestEpochUs;
  const int64_t now = gen + 10 * kMs;
  const Cam cam = CarAt(2, gen, 10, 10, 1000, 900);
  const std::vector<uint8_t> good = CamDatagram(cam, gen);
  const std::vector<uint8_t> pdu = EncodeCam(cam);

  EXPECT_EQ(SendBytes(std::vector<uint8_t>(1401, 0x11), now).reason, CamRejectReason::kOversized);
  EXPECT_EQ(SendBytes({}, now).reason, CamRejectReason::kGnTruncated);
  EXPECT_EQ(SendBytes(std::vector<uint8_t>(good.begin(), good.begin() + 30), now).reason,
            CamRejectReason::kGnTruncated);
  std::vector<uint8_t> gn_v0 = good;
  gn_v0[0] = 0x01;
  EXPECT_EQ(SendBytes(gn_v0, now).reason, CamRejectReason::kGnWrongVersion);
  std::vector<uint8_t> secured = good;
  secured[0] = 0x12;
  EXPECT_EQ(SendBytes(secured, now).reason, CamRejectReason::kGnSecured);
  std::vector<uint8_t> other_port = good;
  other_port[41] = 0xD2;  // 2001 -> 2002 (0x07D1 -> 0x07D2)
  EXPECT_EQ(SendBytes(other_port, now).reason, CamRejectReason::kNotCamPort);

  // UPER: the CAM cut short inside the GN packet (lengths consistent), a trailing octet, a
  // non-zero padding bit.
  const std::vector<uint8_t> cut(pdu.begin(), pdu.begin() + 20);
  EXPECT_EQ(SendBytes(WithPayload(good, cut), now).reason, CamRejectReason::kTruncated);
  std::vector<uint8_t> trailing = pdu;
  trailing.push_back(0);
  EXPECT_EQ(SendBytes(WithPayload(good, trailing), now).reason, CamRejectReason::kTrailing);

  // Wrong version: a V1.3 CAM (protocolVersion 1) and a DENM header on the CAM port.
  std::vector<uint8_t> v1 = pdu;
  v1[0] = 1;
  EXPECT_EQ(SendBytes(WithPayload(good, v1), now).reason, CamRejectReason::kWrongVersion);
  std::vector<uint8_t> denm_id = pdu;
  denm_id[1] = kMessageIdDenm;
  EXPECT_EQ(SendBytes(WithPayload(good, denm_id), now).reason, CamRejectReason::kWrongMessageId);

  // A constraint violation: headingValue is the 12 bits from bit 208 (header 48,
  // generationDeltaTime 16, CamParameters ext + 2 presence 3, BasicContainer ext 1 + stationType
  // 8 + referencePosition 123, HF CHOICE ext + index 2, seven presence bits 7). 4095 > 3601.
  std::vector<uint8_t> bad_heading = pdu;
  bad_heading[26] = 0xFF;
  bad_heading[27] |= 0xF0;
  const auto r = SendBytes(WithPayload(good, bad_heading), now);
  EXPECT_EQ(r.reason, CamRejectReason::kConstraint);
  EXPECT_NE(r.detail.find("heading"), std::string::npos) << r.detail;

  EXPECT_EQ(rx_.stats().accepted, 0);
  EXPECT_EQ(rx_.stats().received, 11);
  EXPECT_EQ(rx_.stats().rejected_total(), 11);
  for (CamRejectReason reason :
       {CamRejectReason::kOversized, CamRejectReason::kGnWrongVersion, CamRejectReason::kGnSecured,
        CamRejectReason::kNotCamPort, CamRejectReason::kTruncated, CamRejectReason::kTrailing,
        CamRejectReason::kWrongVersion, CamRejectReason::kWrongMessageId,
        CamRejectReason::kConstraint}) {
    EXPECT_EQ(Count(reason), 1) << CamRejectReasonName(reason);
  }
  EXPECT_EQ(Count(CamRejectReason::kGnTruncated), 2);
  // ... and the receiver still takes a good CAM.
  EXPECT_TRUE(SendBytes(good, now).report.has_value());
}

TEST_F(CamReceiverTest, StaleFutureAndImplausibleCamsAreRejected) {
  const int64_t now = kTestEpochUs + 5000 * kMs;
  // 50 ms in the future (> 40 ms), 2.5 s old (> 2 s).
  EXPECT_EQ(Send(CarAt(3, now + 50 * kMs, 0, 0, 0, 0), now + 50 * kMs, now).reason,
            CamRejectReason::kFuture);
  EXPECT_TRUE(Send(CarAt(30, now + 30 * kMs, 0, 0, 0, 0), now + 30 * kMs, now).report);
  EXPECT_EQ(Send(CarAt(3, now - 2500 * kMs, 0, 0, 0, 0), now - 2500 * kMs, now).reason,
            CamRejectReason::kStale);
  Cam unavailable = CarAt(4, now, 0, 0, 0, 0);
  unavailable.reference_position.latitude = kLatitudeUnavailable;
  EXPECT_EQ(Send(unavailable, now, now).reason, CamRejectReason::kPositionUnavailable);
  EXPECT_EQ(Send(CarAt(5, now, 1500, 0, 1000, 900), now, now).reason, CamRejectReason::kTooFar);
  EXPECT_EQ(Send(CarAt(6, now, 10, 0, 7500, 900), now, now).reason,
            CamRejectReason::kImplausibleSpeed);  // 75 m/s
  Cam hard_brake = CarAt(8, now, 10, 0, 1000, 900);
  hard_brake.vehicle_hf->longitudinal_acceleration = {-120, 5};  // -12 m/s2
  EXPECT_EQ(Send(hard_brake, now, now).reason, CamRejectReason::kImplausibleAcceleration);
  Cam rsu = CarAt(9, now, 0, 0, 0, 0);
  rsu.vehicle_hf.reset();
  rsu.rsu_hf = RsuContainerHighFrequency{};
  EXPECT_EQ(Send(rsu, now, now).reason, CamRejectReason::kNotVehicle);
  EXPECT_EQ(rx_.stats().accepted, 1);
}

TEST_F(CamReceiverTest, PerStationOrderRateAndJumpChecks) {
  const int64_t t0 = kTestEpochUs;
  ASSERT_TRUE(Send(CarAt(11, t0, 0, 0, 1400, 900), t0, t0).report);
  // The same CAM again (a duplicate or a replay): out of order.
  EXPECT_EQ(Send(CarAt(11, t0, 0, 0, 1400, 900), t0, t0 + 5 * kMs).reason,
            CamRejectReason::kOutOfOrder);
  // 100 m in 100 ms at 14 m/s: a jump.
  EXPECT_EQ(
      Send(CarAt(11, t0 + 100 * kMs, 100, 0, 1400, 900), t0 + 100 * kMs, t0 + 100 * kMs).reason,
      CamRejectReason::kImplausibleJump);
  // 14 -> 30 m/s in 100 ms (160 m/s2).
  EXPECT_EQ(
      Send(CarAt(11, t0 + 200 * kMs, 2.8, 0, 3000, 900), t0 + 200 * kMs, t0 + 200 * kMs).reason,
      CamRejectReason::kImplausibleAcceleration);
  // A consistent next CAM is fine.
  EXPECT_TRUE(
      Send(CarAt(11, t0 + 300 * kMs, 4.2, 0, 1400, 900), t0 + 300 * kMs, t0 + 300 * kMs).report);

  // A flood: 10 CAMs 1 ms apart. Bucket of 3 at 12 Hz: the first 3 pass, the rest are limited.
  const int64_t t1 = t0 + 10000 * kMs;
  int accepted = 0;
  for (int k = 0; k < 10; ++k) {
    const int64_t g = t1 + k * kMs;
    if (Send(CarAt(12, g, 0.01 * k, 0, 1000, 900), g, g).report) ++accepted;
  }
  EXPECT_EQ(accepted, 3);
  EXPECT_EQ(Count(CamRejectReason::kRateLimited), 7);
}

TEST_F(CamReceiverTest, SilentStationsExpireAndPseudonymsAreNewStations) {
  const int64_t t0 = kTestEpochUs;
  ASSERT_TRUE(Send(CarAt(21, t0, 0, 0, 1000, 900), t0, t0).report);
  ASSERT_TRUE(Send(CarAt(22, t0, 5, 5, 1000, 900), t0, t0).report);
  EXPECT_TRUE(rx_.Expire(t0 + 1400 * kMs).empty());
  ASSERT_TRUE(
      Send(CarAt(22, t0 + 1000 * kMs, 15, 5, 1000, 900), t0 + 1000 * kMs, t0 + 1000 * kMs).report);
  const std::vector<uint32_t> gone = rx_.Expire(t0 + 1600 * kMs);
  ASSERT_EQ(gone.size(), 1u);
  EXPECT_EQ(gone[0], 21u);
  ASSERT_EQ(rx_.Active().size(), 1u);
  EXPECT_EQ(rx_.Active()[0].station_id, 22u);
  // Station 22 changes pseudonym to 23 at the same place: a new station, accepted at once.
  EXPECT_TRUE(
      Send(CarAt(23, t0 + 1700 * kMs, 22, 5, 1000, 900), t0 + 1700 * kMs, t0 + 1700 * kMs).report);
  EXPECT_EQ(rx_.stats().expired, 1);
}

TEST_F(CamReceiverTest, AStationThatJumpedIsAcceptedAgainAfterExpiry) {
  // A GNSS re-acquisition moves a car 200 m: its CAMs are rejected as jumps until the old track
  // expires, then the new position is believed.
  const int64_t t0 = kTestEpochUs;
  ASSERT_TRUE(Send(CarAt(31, t0, 0, 0, 1000, 900), t0, t0).report);
  int64_t t = t0;
  int rejected = 0;
  for (int k = 1; k <= 20; ++k) {
    t = t0 + k * 100 * kMs;
    if (!Send(CarAt(31, t, 200 + k, 0, 1000, 900), t, t).report) ++rejected;
  }
  EXPECT_EQ(rejected, 15);  // 100 .. 1500 ms; at 1600 ms the 1.5 s expiry has passed
  EXPECT_EQ(Count(CamRejectReason::kImplausibleJump), 15);
}

TEST_F(CamReceiverTest, AnUnsetReceiverClockIsItsOwnReason) {
  const auto r = Send(CarAt(41, kTestEpochUs, 0, 0, 0, 0), kTestEpochUs, /*now_us=*/5 * kMs);
  EXPECT_EQ(r.reason, CamRejectReason::kReceiverClock);
  EXPECT_STREQ(CamRejectReasonName(r.reason), "receiver_clock");
}

// ExteriorLights (ETSI TS 102 894-2): bit 0 = lowBeamHeadlightsOn is the octet's MSB, bit 2
// leftTurnSignalOn = 0x20, bit 3 rightTurnSignalOn = 0x10. A hand-built CAM with each pattern
// goes through our encoder and decoder and its turn indicator is read from the decoded octet.
TEST(ExteriorLights, TheTurnSignalBitsGiveTheIndicator) {
  EXPECT_EQ(kLowBeamHeadlightsOn, 0x80);
  EXPECT_EQ(kLeftTurnSignalOn, 0x20);
  EXPECT_EQ(kRightTurnSignalOn, 0x10);
  EXPECT_EQ(kParkingLightsOn, 0x01);
  const struct {
    uint8_t lights;
    core::Indicator want;
  } cases[] = {
      {0x00, core::Indicator::kNone},  {0x20, core::Indicator::kLeft},
      {0x10, core::Indicator::kRight}, {0x30, core::Indicator::kNone},  // both: hazard lights
      {0x88, core::Indicator::kNone},   // low beam + daytime running lights
      {0xA8, core::Indicator::kLeft},   // low beam + left + daytime running
      {0x5F, core::Indicator::kRight},  // everything but low beam and left
      {0xFF, core::Indicator::kNone},   // every light, hazard included
      {0x40, core::Indicator::kNone},   // high beam (bit 1), not a turn signal
      {0x08, core::Indicator::kNone},   // bit 4: the left signal read LSB-first would be here
  };
  for (const auto& c : cases) {
    Cam cam = PassengerCarCam(9, kTestEpochUs, 481372000, 115762000, 1000, 900);
    BasicVehicleContainerLowFrequency lf;
    lf.vehicle_role = 0;
    lf.exterior_lights = c.lights;
    cam.low_frequency = lf;
    const std::vector<uint8_t> pdu = EncodeCam(cam);
    const Cam back = DecodeCam(pdu.data(), pdu.size());
    ASSERT_TRUE(back.low_frequency.has_value());
    EXPECT_EQ(back.low_frequency->exterior_lights, c.lights);
    EXPECT_EQ(IndicatorFromExteriorLights(back.low_frequency->exterior_lights), c.want)
        << static_cast<int>(c.lights);
  }
}

// The low-frequency container comes at most every 500 ms: a CAM without it reports the
// station's last exteriorLights for up to 1 s after that container's generation.
TEST_F(CamReceiverTest, ExteriorLightsAreHeldForOneSecond) {
  const int64_t t0 = kTestEpochUs;
  auto cam_at = [&](int k, std::optional<uint8_t> lights) {
    const int64_t gen = t0 + k * 100 * kMs;
    Cam cam = CarAt(51, gen, -40.0 + 1.0 * k, -1.75, 1000, 900);
    if (lights) {
      BasicVehicleContainerLowFrequency lf;
      lf.exterior_lights = *lights;
      cam.low_frequency = lf;
    }
    return Send(cam, gen, gen + 5 * kMs);
  };
  auto r = cam_at(0, std::nullopt);  // nothing reported yet
  ASSERT_TRUE(r.report) << r.detail;
  EXPECT_FALSE(r.report->exterior_lights);
  r = cam_at(1, uint8_t{0x20});  // left
  ASSERT_TRUE(r.report);
  EXPECT_EQ(r.report->exterior_lights, uint8_t{0x20});
  for (int k = 2; k <= 11; ++k) {  // 100 .. 1000 ms after it: held
    r = cam_at(k, std::nullopt);
    ASSERT_TRUE(r.report) << k;
    EXPECT_EQ(r.report->exterior_lights, uint8_t{0x20}) << k;
  }
  r = cam_at(12, std::nullopt);  // 1100 ms after it: unknown
  ASSERT_TRUE(r.report);
  EXPECT_FALSE(r.report->exterior_lights);
  r = cam_at(13, uint8_t{0x00});  // a new container: the indicator is off
  ASSERT_TRUE(r.report);
  EXPECT_EQ(r.report->exterior_lights, uint8_t{0x00});
  r = cam_at(14, std::nullopt);
  ASSERT_TRUE(r.report);
  EXPECT_EQ(r.report->exterior_lights, uint8_t{0x00});
  EXPECT_EQ(rx_.Active()[0].exterior_lights, uint8_t{0x00});
}

TEST(CamReceiverConfigTest, EveryReasonHasAName) {
  for (int i = 1; i < static_cast<int>(CamRejectReason::kCount); ++i) {
    EXPECT_STRNE(CamRejectReasonName(static_cast<CamRejectReason>(i)), "unknown") << i;
  }
}

TEST(CamReceiverConfigTest, BadConfigurationIsRefused) {
  CamReceiverConfig c;
  c.max_speed_mps = 0;
  EXPECT_THROW(CamReceiver(c, TestSiteOrigin()), core::Error);
  EXPECT_THROW(CamReceiver(CamReceiverConfig{}, core::GeoPosition{91, 0, 0}), core::Error);
  CamReceiverConfig hold;
  hold.exterior_lights_hold_ms = -1;
  EXPECT_THROW(CamReceiver(hold, TestSiteOrigin()), core::Error);
}

}  // namespace
}  // namespace p2cws::v2x
