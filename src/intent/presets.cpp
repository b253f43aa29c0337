#include "intent/presets.h"

#include "core/error.h"

namespace p2cws::intent {
namespace {

Preset Reference() {
  Preset p;
  p.name = "paper";
  p.description =
      "the paper's best with-state model: GRU 3x128, c 0.5 s, h 1.5 s, reference scheme";
  p.spec.arch = Arch::kGru;
  p.spec.layers = 3;
  p.spec.hidden = 128;
  p.protocol.context_s = 0.5;
  p.protocol.horizons_s = {1.5};
  return p;
}

// Chosen by grouped 8-fold cross-validation by video on train (docs/INTENTION.md), never on
// val: logistic regression (FFNN with one layer) on the flattened 7-row window of the features
// that carry the signal (p_speed, e_dist, e_angle, e_loc one-hot; the pose and the vehicle /
// group columns only added cross-scene overfitting), dense training windows, z-scored inputs,
// a 5-seed ensemble.
Preset CoreRecipe() {
  Preset p;
  p.spec.arch = Arch::kFfnn;
  p.spec.layers = 1;
  p.spec.hidden = 1;  // unused by a one-layer FFNN
  p.features.pose = false;
  p.features.location_onehot = true;
  p.features.drop = {"n_group", "v_dist", "v_angle", "v_speed"};
  p.protocol.context_s = 0.5;
  p.protocol.horizons_s = {1.5};
  p.train.stride = WindowStride::kDense;
  p.train.standardize = true;
  p.train.lr = 1e-3;
  p.train.batch_size = 64;
  p.train.epochs = 6;
  p.train.lr_step_epochs = 4;
  p.train.clip_norm = 1.0;
  p.train.select = SelectBy::kLastEpoch;  // val is not used to pick anything
  p.train.ensemble = 5;
  return p;
}

// With state: the heads predict a *change* of state, and the model flips the copy-state
// prediction only when P(change) > 0.65 (out-of-fold, P(change) above 0.6-0.7 was right in
// most cases; below, wrong more often than right).
Preset BestState() {
  Preset p = CoreRecipe();
  p.name = "best-state";
  p.description =
      "change-head logistic ensemble (5) on p_speed, e_dist, e_angle, e_loc one-hot + state, "
      "c 0.5 s, h 1.5 s, dense windows, flips the current state only when P(change) > 0.65";
  p.features.with_state = true;
  p.train.predict_change = true;
  p.train.threshold = 0.65f;
  return p;
}

Preset BestNoState() {
  Preset p = CoreRecipe();
  p.name = "best-nostate";
  p.description =
      "logistic ensemble (5) on p_speed, e_dist, e_angle, e_loc one-hot, no state, c 0.5 s, "
      "h 1.5 s, dense windows";
  p.features.with_state = false;
  return p;
}

}  // namespace

std::vector<std::string> PresetNames() { return {"best-state", "best-nostate", "paper"}; }

Preset GetPreset(const std::string& name) {
  if (name == "best-state") return BestState();
  if (name == "best-nostate") return BestNoState();
  if (name == "paper") return Reference();
  std::string known;
  for (const auto& n : PresetNames()) known += (known.empty() ? "" : ", ") + n;
  throw core::Error("unknown preset '" + name + "' (known: " + known + ")");
}

}  // namespace p2cws::intent
