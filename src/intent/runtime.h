// Runtime crossing-intention inference for the live pipeline: one model file, one batched
// forward pass over every pedestrian of a frame. Torch-free header.
//
// Contract
//   Create(config)    loads the model file once (core::Error naming the file on any problem).
//   Process(peds)     per call: the last T rows of each pedestrian's F_t history (T = the
//                     model's context rows; the live FeatureBuilder samples at 15 Hz, so T rows
//                     cover the model's context) are stacked into one [P, T, D] batch; outputs
//                     P(crossing) per horizon in the input order. Pedestrians with fewer than T
//                     rows come back with ready = false. No allocation after the first calls of a
//                     given batch size; safe from one thread at a time.
//
//   auto rt = IntentRuntime::Create({"out/best-state.p2int", /*threads=*/1});
//   rt->Process(histories, &estimates);
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "features/pcnc_csv.h"
#include "intent/intent_model.h"

namespace p2cws::intent {

struct PedestrianHistory {
  int track_id = -1;
  const features::PcncRow* rows = nullptr;  // temporal order, newest last
  int count = 0;
};

struct IntentionEstimate {
  int track_id = -1;
  bool ready = false;             // false: fewer rows than the model's context
  int64_t frame = 0;              // frame of the newest row used
  std::vector<float> p_crossing;  // per horizon (model's order), P(crossing at t + h)
  std::vector<uint8_t> crossing;  // the model's decision (Decide() with its thresholds)
};

class IntentRuntime {
 public:
  struct Config {
    std::string model_path;
    int threads = 1;  // LibTorch intra-op threads (process-wide; set before each batch)
  };
  static std::unique_ptr<IntentRuntime> Create(const Config& config);
  static std::unique_ptr<IntentRuntime> FromModel(IntentModel model, int threads);

  void Process(const std::vector<PedestrianHistory>& peds, std::vector<IntentionEstimate>* out);

  const ModelInfo& info() const { return model_.info(); }

 private:
  IntentRuntime(IntentModel model, int threads);
  IntentModel model_;
  int threads_;
  std::vector<float> x_, p_;
  std::vector<int> ready_;
};

// Process-wide LibTorch intra-op thread count, OpenBLAS's too when it is the BLAS in use
// (torch-free wrappers).
void SetTorchThreads(int n);
int TorchThreads();

}  // namespace p2cws::intent
