// A trained crossing-intention model: architecture (Table III), feature normalisation,
// window protocol and weights, in one file that training writes and the runtime loads.
// Torch-free header (LibTorch stays inside src/intent/*.cpp).
//
//   IntentModel m = IntentModel::Load("out/best-state.p2int");   // once
//   m.PredictProba(x, batch, probs);                              // many times, one thread
//
// File layout (little endian): "P2CWSINT" | u32 format version | u64 n | n bytes of JSON
// (ModelInfo) | u64 tensor count | per tensor: u32 name length, name, u32 rank, i64 dims,
// float32 data. Load checks every field and tensor shape and names the file and the field on
// any mismatch.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "features/feature_vector.h"
#include "intent/windowing.h"

namespace p2cws::intent {

enum class Arch { kFfnn, kGru, kTransformer };
const char* ArchName(Arch a);
Arch ParseArch(const std::string& s);  // throws core::Error on an unknown name

// Table III sizes. FFNN: `layers` Linear layers in all (layers - 1 hidden of `hidden` units,
// ReLU) + one Linear head per horizon; layers = 1 is logistic regression on the flattened
// window. GRU: `layers` stacked GRU layers of `hidden` units, ReLU on the last step, heads.
// Transformer: F_t zero-padded to d_model = a multiple of `heads` (52 for 50/51), sinusoidal
// positional encoding over time, `layers` encoder layers with d_ff = `hidden`, heads on the last
// step. These reproduce the parameter counts of Table III (e.g. 11,522 / 14,562 / 29,394).
struct ModelSpec {
  Arch arch = Arch::kGru;
  int layers = 2;
  int hidden = 64;
  int heads = 4;  // transformer only
  float dropout =
      0.f;  // transformer: PE + encoder layers (reference 0.1); FFNN/GRU: between layers
};

struct ModelInfo {
  ModelSpec spec;
  features::FeatureConfig features;
  WindowProtocol protocol;
  int input_dim = 0;                // D = FeatureDim(features)
  int context_rows = 0;             // T = protocol.ContextRows()
  bool predict_change = false;      // heads give P(state flips); needs with_state
  std::vector<float> feature_mean;  // size D or empty: x' = (x - mean) / std before the net
  std::vector<float> feature_std;
  std::vector<float> thresholds;  // per horizon; see Decide() in metrics.h (with state: flip
                                  // iff P(change) > t, without: crossing iff P(cross) > t)
  int members = 1;                // ensemble size (probabilities averaged)
  std::string training_json;      // free-form record of how it was trained (JSON object)

  void Validate(const std::string& where) const;  // throws core::Error naming `where`
  // Rows per second the model's windows were built from (PCNC: one row per 30 fps frame).
  double RowRateHz() const { return protocol.video_fps; }
};

class IntentModel {
 public:
  // Fresh, randomly initialised networks (torch::manual_seed(seed) first) for `info`.
  static IntentModel Create(const ModelInfo& info, uint64_t seed);
  static IntentModel Load(const std::string& path);
  void Save(const std::string& path) const;

  IntentModel(IntentModel&&) noexcept;
  IntentModel& operator=(IntentModel&&) noexcept;
  ~IntentModel();

  const ModelInfo& info() const;
  ModelInfo& mutable_info();
  int InputDim() const { return info().input_dim; }
  int ContextRows() const { return info().context_rows; }
  int NumHorizons() const { return static_cast<int>(info().protocol.horizons_s.size()); }
  int64_t NumParameters() const;  // of one member

  // x: batch * T * D raw F_t (as AssembleFt writes them); out: batch * H probabilities of
  // crossing at each horizon. Inference mode, no gradients; safe from one thread at a time.
  void PredictProba(const float* x, int batch, float* out) const;

  // For the trainer: member networks are exposed through an opaque handle.
  struct Impl;
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  explicit IntentModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Parameter count of one network of this spec for input size D, T context rows, H heads.
int64_t CountParameters(const ModelSpec& spec, int D, int T, int H);

}  // namespace p2cws::intent
