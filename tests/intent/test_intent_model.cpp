// Models, training, the model file and runtime inference. Tiny models and few epochs: the whole
// file runs in well under a minute on 2 cores.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "features/pcnc_csv.h"
#include "intent/crossval.h"
#include "intent/dataset.h"
#include "intent/intent_model.h"
#include "intent/metrics.h"
#include "intent/presets.h"
#include "intent/runtime.h"
#include "intent/trainer.h"

namespace p2cws::intent {
namespace {

namespace fs = std::filesystem;

// Synthetic pedestrians, rows every frame: p_speed = b + s * 0.05 * t with a random offset b
// (uninformative on its own) and a slope sign s; crossing = (s > 0) on every row. The label is a
// function of the *trend* over the context, so a model must read the time axis to learn it.
std::vector<features::PcncTrack> TrendTracks(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> off(-1.f, 1.f), slope(0.5f, 1.f), noise(-0.003f, 0.003f);
  std::vector<features::PcncTrack> out;
  for (int i = 0; i < n; ++i) {
    features::PcncTrack t{"", std::to_string(i), "1", {}};
    const float b = off(rng), s = (i % 2 ? 1.f : -1.f) * slope(rng);
    for (int f = 0; f < 90; ++f) {
      features::PcncRow r;
      r.frame = f;
      r.values.fill(0.f);
      r.values[features::kColPSpeed] = b + s * 0.05f * f + noise(rng);
      r.values[features::kColEDist] = off(rng);  // distractor
      r.crossing = s > 0 ? 1 : 0;
      t.rows.push_back(r);
    }
    out.push_back(std::move(t));
  }
  return out;
}

WindowProtocol Protocol() {
  WindowProtocol p;
  p.context_s = 0.5;
  p.horizons_s = {0.5, 1.0};
  return p;
}

features::FeatureConfig NoState() {
  features::FeatureConfig f;
  f.with_state = false;
  return f;
}

TrainConfig FastConfig() {
  TrainConfig c;
  c.epochs = 6;
  c.batch_size = 32;
  c.lr = 1e-2;
  c.lr_step_epochs = 100;
  c.clip_norm = 1.0;
  c.stride = WindowStride::kDense;
  c.standardize = true;
  c.select = SelectBy::kLastEpoch;
  return c;
}

ModelSpec Spec(Arch a, int layers, int hidden) {
  ModelSpec s;
  s.arch = a;
  s.layers = layers;
  s.hidden = hidden;
  return s;
}

std::string TempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("p2cws_intent_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(IntentModel, ParameterCountsReproduceTableIII) {
  // With state (D = 51), c = 0.5 s (T = 7), one head: the paper's N_param column.
  EXPECT_EQ(CountParameters(Spec(Arch::kFfnn, 2, 32), 51, 7, 1), 11522);
  EXPECT_EQ(CountParameters(Spec(Arch::kFfnn, 3, 32), 51, 7, 1), 12578);
  EXPECT_EQ(CountParameters(Spec(Arch::kFfnn, 4, 128), 51, 7, 1), 79106);
  EXPECT_EQ(CountParameters(Spec(Arch::kGru, 2, 32), 51, 7, 1), 14562);
  EXPECT_EQ(CountParameters(Spec(Arch::kGru, 2, 64), 51, 7, 1), 47554);
  EXPECT_EQ(CountParameters(Spec(Arch::kGru, 4, 128), 51, 7, 1), 366978);
  EXPECT_EQ(CountParameters(Spec(Arch::kTransformer, 2, 32), 51, 7, 1), 29394);
  EXPECT_EQ(CountParameters(Spec(Arch::kTransformer, 3, 64), 51, 7, 1), 54118);
  EXPECT_EQ(CountParameters(Spec(Arch::kTransformer, 4, 128), 51, 7, 1), 99002);
}

TEST(IntentModel, FlatAdamWMatchesTorchAdamW) {
  EXPECT_LT(testing::FlatAdamWDeviationFromTorch(25, 3), 2e-6);
}

class LearnsTrend : public ::testing::TestWithParam<Arch> {};

TEST_P(LearnsTrend, FromSyntheticWindows) {
  const auto train =
      BuildWindowSet(TrendTracks(40, 1), Protocol(), WindowStride::kDense, NoState());
  const auto test = BuildWindowSet(TrendTracks(20, 2), Protocol(), WindowStride::kDense, NoState());
  const ModelSpec spec = Spec(GetParam(), 2, 16);
  const IntentModel m = Train(train, nullptr, spec, NoState(), Protocol(), FastConfig());
  const auto ms = Evaluate(test, Predict(m, test));
  for (const auto& h : ms) {
    EXPECT_GE(h.model.Accuracy(), 0.95) << ArchName(GetParam()) << " h " << h.horizon_s;
    EXPECT_NEAR(h.majority.Accuracy(), 0.5, 0.05);  // nothing to gain from the prior
  }
}
INSTANTIATE_TEST_SUITE_P(AllArchitectures, LearnsTrend,
                         ::testing::Values(Arch::kFfnn, Arch::kGru, Arch::kTransformer),
                         [](const auto& info) { return std::string(ArchName(info.param)); });

TEST(IntentModel, TrainingIsDeterministicAndSaveLoadIsExact) {
  const auto train = BuildWindowSet(TrendTracks(12, 5), Protocol(), WindowStride::kDense, {});
  TrainConfig cfg = FastConfig();
  cfg.epochs = 2;
  cfg.ensemble = 2;
  cfg.predict_change = true;
  for (Arch a : {Arch::kFfnn, Arch::kGru, Arch::kTransformer}) {
    ModelSpec spec = Spec(a, 2, 8);
    spec.dropout = a == Arch::kTransformer ? 0.1f : 0.f;
    const IntentModel m1 = Train(train, &train, spec, {}, Protocol(), cfg);
    const IntentModel m2 = Train(train, &train, spec, {}, Protocol(), cfg);
    const auto p1 = Predict(m1, train), p2 = Predict(m2, train);
    ASSERT_EQ(p1, p2) << ArchName(a) << ": same seed, different model";

    const std::string path = TempPath(std::string(ArchName(a)) + ".p2int");
    m1.Save(path);
    const IntentModel back = IntentModel::Load(path);
    fs::remove(path);
    EXPECT_EQ(Predict(back, train), p1) << ArchName(a) << ": predictions changed after load";
    EXPECT_EQ(back.info().members, 2);
    EXPECT_TRUE(back.info().predict_change);
    EXPECT_EQ(back.info().feature_mean, m1.info().feature_mean);
    EXPECT_EQ(back.info().protocol.horizons_s, Protocol().horizons_s);
  }
}

TEST(IntentModel, FeatureOptionsAndThresholdsSurviveTheModelFile) {
  features::FeatureConfig f;
  f.pose = false;
  f.location_onehot = true;
  f.drop = {"v_angle", "n_group"};
  const auto set = BuildWindowSet(TrendTracks(6, 4), Protocol(), WindowStride::kDense, f);
  EXPECT_EQ(set.D, 5 + 6 + 1);
  TrainConfig cfg = FastConfig();
  cfg.epochs = 1;
  cfg.predict_change = true;
  cfg.threshold = 0.7f;
  const IntentModel m = Train(set, nullptr, Spec(Arch::kFfnn, 1, 1), f, Protocol(), cfg);
  const std::string path = TempPath("features.p2int");
  m.Save(path);
  const IntentModel back = IntentModel::Load(path);
  fs::remove(path);
  EXPECT_EQ(back.info().features.drop, f.drop);
  EXPECT_FALSE(back.info().features.pose);
  EXPECT_TRUE(back.info().features.location_onehot);
  EXPECT_EQ(back.info().thresholds, (std::vector<float>{0.7f, 0.7f}));
  EXPECT_EQ(Predict(back, set), Predict(m, set));
  // One-layer FFNN = logistic regression: T*D weights + bias per class and head.
  EXPECT_EQ(back.NumParameters(), 2 * (7 * 12 * 2 + 2));
}

TEST(IntentModel, RuntimeBatchesPedestriansLikeOfflinePrediction) {
  const auto tracks = TrendTracks(6, 9);
  const auto set = BuildWindowSet(tracks, Protocol(), WindowStride::kReference, NoState());
  IntentModel m = Train(set, nullptr, Spec(Arch::kGru, 1, 8), NoState(), Protocol(), FastConfig());
  const auto offline = Predict(m, set);
  // Every window of the set as one pedestrian whose history ends at the window's last row.
  std::vector<PedestrianHistory> peds;
  for (int w = 0; w < set.size(); ++w) {
    const auto& win = set.windows[w];
    peds.push_back({w, tracks[win.track].rows.data(), win.rows.back() + 1});
  }
  peds.push_back({999, tracks[0].rows.data(), 3});  // too short: not ready
  // The runtime wraps the very model whose offline predictions it must reproduce.
  auto rt = IntentRuntime::FromModel(std::move(m), 1);
  std::vector<IntentionEstimate> out;
  rt->Process(peds, &out);
  ASSERT_EQ(out.size(), peds.size());
  for (int w = 0; w < set.size(); ++w) {
    ASSERT_TRUE(out[w].ready);
    for (int h = 0; h < set.H; ++h) EXPECT_NEAR(out[w].p_crossing[h], offline[w * set.H + h], 1e-6);
  }
  EXPECT_FALSE(out.back().ready);
  EXPECT_EQ(out.back().track_id, 999);
}

TEST(IntentModel, IncompatibleModelFilesAreClearErrors) {
  auto expect_error = [](const std::string& path, const std::string& part) {
    try {
      IntentModel::Load(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const core::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(part), std::string::npos) << msg;
    }
  };
  const std::string text = TempPath("text.p2int");
  std::ofstream(text) << "not a model\n";
  expect_error(text, "bad magic");
  expect_error(TempPath("absent.p2int"), "cannot open");

  ModelInfo info;
  info.spec = Spec(Arch::kGru, 1, 16);
  info.protocol = Protocol();
  const std::string good = TempPath("good.p2int");
  IntentModel::Create(info, 1).Save(good);
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write_variant = [&](const std::string& name, const std::string& b) {
    std::string p = TempPath(name);
    std::ofstream(p, std::ios::binary) << b;
    return p;
  };
  // Same-length edit of the header: the tensors no longer fit the architecture.
  std::string shape = bytes;
  shape.replace(shape.find("\"hidden\":16"), 11, "\"hidden\":17");
  expect_error(write_variant("shape.p2int", shape), "has shape");
  std::string arch = bytes;
  arch.replace(arch.find("\"arch\":\"gru\""), 12, "\"arch\":\"rnn\"");
  expect_error(write_variant("arch.p2int", arch), "unknown architecture 'rnn'");
  std::string version = bytes;
  version[8] = 7;
  expect_error(write_variant("version.p2int", version), "format version 7");
  expect_error(write_variant("short.p2int", bytes.substr(0, bytes.size() - 10)), "truncated");
  for (const char* n :
       {"text.p2int", "good.p2int", "shape.p2int", "arch.p2int", "version.p2int", "short.p2int"})
    fs::remove(TempPath(n));
}

TEST(IntentModel, RejectsInconsistentRequests) {
  const auto set = BuildWindowSet(TrendTracks(4, 3), Protocol(), WindowStride::kDense, NoState());
  TrainConfig cfg = FastConfig();
  cfg.predict_change = true;  // change heads without the state input
  EXPECT_THROW(Train(set, nullptr, Spec(Arch::kGru, 1, 8), NoState(), Protocol(), cfg),
               core::Error);
  // Windows built with state given to a no-state model.
  const auto with_state = BuildWindowSet(TrendTracks(4, 3), Protocol(), WindowStride::kDense, {});
  EXPECT_THROW(
      Train(with_state, nullptr, Spec(Arch::kGru, 1, 8), NoState(), Protocol(), FastConfig()),
      core::Error);
  EXPECT_THROW(ParseArch("lstm"), core::Error);
  EXPECT_THROW(GetPreset("nope"), core::Error);
  for (const auto& name : PresetNames()) EXPECT_NO_THROW(GetPreset(name));
}

TEST(CrossValidation, EveryWindowIsPredictedOutOfFold) {
  const auto tracks = TrendTracks(12, 11);
  TrainConfig cfg = FastConfig();
  const auto r =
      CrossValidate(tracks, nullptr, 3, Spec(Arch::kFfnn, 2, 8), NoState(), Protocol(), cfg);
  const auto all = BuildWindowSet(tracks, Protocol(), WindowStride::kReference, NoState());
  EXPECT_EQ(r.windows.size(), all.size());
  ASSERT_EQ(r.pooled.size(), 2u);
  EXPECT_EQ(r.pooled[0].windows(), all.size());
  EXPECT_GE(r.pooled[0].model.Accuracy(), 0.9);
  EXPECT_THROW(
      CrossValidate(tracks, nullptr, 13, Spec(Arch::kFfnn, 2, 8), NoState(), Protocol(), cfg),
      core::Error);
}

// The two presets on the released data: trained on train (val is not used to pick anything),
// scored on the 70 val windows of c = 0.5 s, h = 1.5 s. Reported in docs/INTENTION.md.
TEST(Presets, ReproduceTheReportedValidationNumbers) {
  const std::string dir = core::DataDir() + "/pcnc";
  P2CWS_REQUIRE_SHARED(dir + "/train");
  P2CWS_REQUIRE_SHARED(dir + "/val");
  const auto train_tracks = features::ReadPcncDir(dir + "/train");
  const auto val_tracks = features::ReadPcncDir(dir + "/val");
  for (const char* name : {"best-state", "best-nostate"}) {
    const Preset p = GetPreset(name);
    const auto train = BuildWindowSet(train_tracks, p.protocol, p.train.stride, p.features);
    const auto val = BuildWindowSet(val_tracks, p.protocol, WindowStride::kReference, p.features);
    const IntentModel m = Train(train, &val, p.spec, p.features, p.protocol, p.train);
    const auto ms = Evaluate(val, Predict(m, val), m.info().thresholds, p.features.with_state);
    ASSERT_EQ(ms[0].windows(), 70);
    EXPECT_EQ(ms[0].copy_state.Correct(), 67);  // the protocol's count (test_windowing.cpp)
    EXPECT_EQ(ms[0].majority.Correct(), 44);
    const Confusion& model = ms[0].model;
    const Confusion& copy = ms[0].copy_state;
    if (p.features.with_state) {
      // Against copy-state computed on the same windows: a change-head model keeps the state
      // unless sure, so it may lose at most one window to a false flip (val has 3 state
      // changes, none predictable: docs/INTENTION.md), and never more.
      EXPECT_GE(model.Correct(), copy.Correct() - 1) << name;
      EXPECT_LE(model.fp + model.fn, copy.fp + copy.fn + 1) << name;
      EXPECT_GE(model.tp, copy.tp) << name;  // a crossing pedestrian is never un-flagged
      EXPECT_GE(model.F1(), copy.F1() - 0.02) << name;
    } else {
      // No state to copy: against the best constant predictor on the same windows (majority,
      // 44 of 70 = 0.63). The preset reaches 0.80; a model that learnt nothing scores about
      // majority, one that learnt the wrong sign of a feature far below it.
      EXPECT_GE(model.Correct(), ms[0].majority.Correct() + 10) << name;
      EXPECT_GT(model.F1(), 0.6) << name;  // majority's F1 is 0: it never predicts crossing
    }
  }
}

}  // namespace
}  // namespace p2cws::intent
