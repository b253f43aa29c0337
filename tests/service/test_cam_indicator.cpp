// A CAM's turn indicator end to end up to the warning engine: our encoder's CAM with
// leftTurnSignalOn in its low-frequency container, received (GN/BTP, CamReceiver), turned into
// the validator's report (service::VehicleReportFromCam) and given to the engine as the
// vehicle's indicator, raises the left route's probability (maneuver_p) of the CPTA left turn.
#include <gtest/gtest.h>

#include "service/cam_input.h"
#include "v2x/cam.h"
#include "v2x_samples.h"
#include "warn/scenario.h"
#include "warn/scenario_bench.h"

namespace p2cws::service {
namespace {

constexpr int64_t kMs = 1000;

// The indicator the validator gets from two CAMs of a station 500 ms apart: the first with its
// low-frequency container (exteriorLights `lights`), the second without one.
std::optional<core::Indicator> IndicatorViaCams(uint8_t lights) {
  const core::GeoPosition origin = v2x::testing::TestSiteOrigin();
  v2x::CamReceiver rx(v2x::CamReceiverConfig{}, origin);
  const core::LocalTangentPlane site(origin);
  std::optional<core::Indicator> out;
  for (int k = 0; k < 2; ++k) {
    const int64_t gen = v2x::testing::kTestEpochUs + k * 500 * kMs;
    const core::GeoPosition g = site.ToGeo({-40.0 + 2.0 * k, -1.75});
    v2x::Cam cam =
        v2x::testing::PassengerCarCam(77, gen, static_cast<int32_t>(std::lround(g.lat_deg * 1e7)),
                                      static_cast<int32_t>(std::lround(g.lon_deg * 1e7)), 417, 900);
    if (k == 0) {
      v2x::BasicVehicleContainerLowFrequency lf;
      lf.exterior_lights = lights;
      cam.low_frequency = lf;
    }
    const std::vector<uint8_t> d = v2x::testing::CamDatagram(cam, gen);
    const auto r = rx.Receive(d.data(), d.size(), gen + 5 * kMs);
    EXPECT_TRUE(r.report) << r.detail;
    if (!r.report) return std::nullopt;
    const io::VehicleReport rep = VehicleReportFromCam(*r.report);
    EXPECT_EQ(rep.id, "its-77");
    out = rep.indicator;
  }
  return out;
}

TEST(CamIndicator, ALeftTurnSignalRaisesTheLeftRoutesProbability) {
  const auto left = IndicatorViaCams(v2x::kLowBeamHeadlightsOn | v2x::kLeftTurnSignalOn);
  ASSERT_TRUE(left);
  EXPECT_EQ(*left, core::Indicator::kLeft);
  const auto hazard = IndicatorViaCams(v2x::kLeftTurnSignalOn | v2x::kRightTurnSignalOn);
  ASSERT_TRUE(hazard);
  EXPECT_EQ(*hazard, core::Indicator::kNone);

  // CPTA left turn at 15 km/h: the approach's three successors, the left one conflicting.
  warn::Scenario s = warn::LoadScenario(std::string(P2CWS_SOURCE_DIR) +
                                        "/tests/scenarios/cpta_left_far_15kmh.yaml");
  ASSERT_EQ(s.vehicles.size(), 1u);
  ASSERT_FALSE(s.vehicles[0].indicator);
  const warn::ScenarioResult plain = warn::RunScenario(s);
  s.vehicles[0].indicator = left;
  const warn::ScenarioResult shown = warn::RunScenario(s);
  ASSERT_FALSE(plain.events.empty());
  ASSERT_FALSE(shown.events.empty());
  EXPECT_EQ(plain.events.front().maneuver, core::Maneuver::kLeft);
  EXPECT_EQ(shown.events.front().maneuver, core::Maneuver::kLeft);
  // Without evidence the three successors share the prior (the speed factor 1 for each);
  // P(left | indicator left) = 0.75 / (0.75 + 2 x 0.02) = 0.949 (docs/WARNINGS.md).
  EXPECT_LT(plain.events.front().maneuver_p, 0.5);
  EXPECT_NEAR(shown.events.front().maneuver_p, 0.75 / (0.75 + 0.02 + 0.02), 0.02);
  // Hazard lights are no turn evidence: P(none | left) = 0.23 vs P(none | straight) = 0.96.
  s.vehicles[0].indicator = hazard;
  const warn::ScenarioResult none = warn::RunScenario(s);
  ASSERT_FALSE(none.events.empty());
  EXPECT_LT(none.events.front().maneuver_p, plain.events.front().maneuver_p);
}

}  // namespace
}  // namespace p2cws::service
