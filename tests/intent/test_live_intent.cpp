// Intention in the running pipeline (intent/live.h): rows resampled to the model's row rate,
// categorical columns held, the model-mode check, smoothing and hysteresis.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "intent/live.h"

namespace p2cws::intent {
namespace {

// A logistic model on p_speed alone (50-d F_t without state, T = 7 rows at 30 Hz).
std::unique_ptr<IntentRuntime> TinyRuntime(const std::string& mode = "pcnc") {
  ModelInfo info;
  info.spec.arch = Arch::kFfnn;
  info.spec.layers = 1;
  info.features.with_state = false;
  info.features.mode = mode;
  info.protocol.context_s = 0.5;  // T = floor(15 * 0.5) = 7 rows
  info.protocol.horizons_s = {1.0, 1.5};
  return IntentRuntime::FromModel(IntentModel::Create(info, 3), 1);
}

LivePedestrian Ped(int id, double p_speed, int e_loc) {
  LivePedestrian p;
  p.track_id = id;
  p.values.fill(0.0);
  p.values[features::kFeatPSpeed] = p_speed;
  p.values[features::kFeatELoc] = e_loc;
  p.values[features::kFeatVAngle] = std::nan("");  // undefined: stays undefined where both are
  return p;
}

TEST(LiveIntent, TenFpsRowsAreResampledToThirtyHz) {
  LiveIntentConfig c;
  auto live = LiveIntent::FromRuntime(TinyRuntime(), c);
  ASSERT_EQ(live->ContextRows(), 7);
  ASSERT_DOUBLE_EQ(live->RowRateHz(), 30.0);
  std::vector<LiveEstimate> out;
  // 10 fps observations: p_speed 0.0, 0.1, 0.2, 0.3; e_loc switches from 6 to 11 at t = 0.2.
  const double speeds[] = {0.0, 0.1, 0.2, 0.3};
  const int locs[] = {6, 6, 11, 11};
  for (int k = 0; k < 4; ++k) {
    live->Process(k * 100000, {Ped(1, speeds[k], locs[k])}, &out);
    // The window spans (T - 1) / 30 = 0.2 s: ready from t = 0.2 s on, never from three frames
    // taken as 0.1 s of rows.
    EXPECT_EQ(out[0].ready, k >= 2) << "k = " << k;
  }
  std::vector<features::PcncRow> rows;
  ASSERT_TRUE(live->WindowRows(1, 300000, &rows));
  ASSERT_EQ(rows.size(), 7u);
  for (int k = 0; k < 7; ++k) {
    const double t = 0.1 + k / 30.0;                                   // 0.1, 0.133, ..., 0.3 s
    EXPECT_NEAR(rows[k].values[features::kFeatPSpeed], t, 1e-6) << k;  // linear in time
    // Held, not interpolated: 6 before t = 0.2, 11 from it.
    EXPECT_EQ(rows[k].values[features::kFeatELoc], t < 0.2 - 1e-9 ? 6.f : 11.f) << k;
    EXPECT_TRUE(std::isnan(rows[k].values[features::kFeatVAngle]));
  }
  ASSERT_EQ(out[0].p_raw.size(), 2u);
}

TEST(LiveIntent, SmoothingIsAnExponentialAverageWithHysteresis) {
  LiveIntentConfig c;
  c.smoothing_tau_s = 0.3;
  auto live = LiveIntent::FromRuntime(TinyRuntime(), c);
  std::vector<LiveEstimate> out;
  float prev = 0;
  for (int k = 0; k < 8; ++k) {
    // A changing input so that the raw output changes.
    live->Process(k * 100000, {Ped(1, 0.5 * (k % 3), 6)}, &out);
    if (!out[0].ready) continue;
    if (k == 2) {
      EXPECT_FLOAT_EQ(out[0].p_smoothed[0], out[0].p_raw[0]);  // the first value
    } else {
      const double a = 1 - std::exp(-0.1 / 0.3);
      EXPECT_NEAR(out[0].p_smoothed[0], prev + a * (out[0].p_raw[0] - prev), 1e-6) << k;
    }
    const float p = out[0].p_smoothed[0];
    if (p >= 0.6f) EXPECT_EQ(out[0].crossing[0], 1);
    if (p <= 0.4f) EXPECT_EQ(out[0].crossing[0], 0);
    prev = p;
  }
}

TEST(LiveIntent, RefusesAModelOfTheOtherFeatureMode) {
  LiveIntentConfig c;
  c.model_path = "m.p2int";
  c.feature_mode = "metric";
  try {
    LiveIntent::FromRuntime(TinyRuntime("pcnc"), c);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("trained on `pcnc` features"), std::string::npos) << m;
    EXPECT_NE(m.find("`metric`"), std::string::npos) << m;
  }
  c.feature_mode = "metric";
  EXPECT_NO_THROW(LiveIntent::FromRuntime(TinyRuntime("metric"), c));
}

TEST(LiveIntent, GapRestartsTheContextAndForgetFrees) {
  auto live = LiveIntent::FromRuntime(TinyRuntime(), {});
  std::vector<LiveEstimate> out;
  for (int k = 0; k < 3; ++k) live->Process(k * 100000, {Ped(1, 0.1, 6)}, &out);
  EXPECT_TRUE(out[0].ready);
  // 1 s later (> max_gap_s): the old rows are not this context.
  live->Process(1200000, {Ped(1, 0.1, 6)}, &out);
  EXPECT_FALSE(out[0].ready);
  live->Forget(1);
  std::vector<features::PcncRow> rows;
  EXPECT_FALSE(live->WindowRows(1, 1200000, &rows));
}

}  // namespace
}  // namespace p2cws::intent
