// Crossing intention in the running pipeline: each pedestrian track's feature rows, resampled
// to the rate the model was trained on, one batched IntentRuntime call per frame, then
// smoothing and a decision with hysteresis.
//
// Contract
//   Inputs : per frame, for every pedestrian track: its id, the frame time t_us, its F_t values
//            (features::FeatureValues, PCNC encoding, NaN where the extractor leaves one undefined)
//            and the run-time crossing-state estimate (inside a road / crosswalk polygon).
//   Outputs: per pedestrian, P(crossing) per horizon (raw and smoothed) and the decision;
//            `ready` = false until the track's history covers the model's context.
//   Rates  : the model's windows are T rows at its row rate R (PCNC: T = 7 rows of a 30 fps
//            video, 0.2 s). At time t the window holds the rows at t - (T-1-k)/R, k = 0..T-1,
//            interpolated from the track's observations (linear for continuous columns; held
//            from the last observation at or before the time for n_group, e_loc and the state).
//            A 10 fps source therefore gives the model 30 Hz rows that span the same 0.2 s,
//            never three source frames as if they were 0.1 s.
//   Smooth : p_s += (1 - exp(-dt / smoothing_tau_s)) (p - p_s) per horizon; crossing decision
//            turns on at p_s >= on_threshold and off at p_s <= off_threshold (hysteresis).
//   Errors : Create() throws core::Error naming the model file or the mismatch (feature mode).
// Not thread-safe; the per-track history is freed by Forget().
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "features/feature_values.h"
#include "features/pcnc_csv.h"
#include "intent/runtime.h"

namespace p2cws::intent {

struct LiveIntentConfig {
  std::string model_path;
  std::string feature_mode;      // the pipeline's mode; empty = accept the model's
  int threads = 1;               // LibTorch threads (set once, process-wide)
  double smoothing_tau_s = 0.3;  // EMA time constant of P(crossing); 0 = no smoothing
  double on_threshold = 0.6;     // decision hysteresis
  double off_threshold = 0.4;
  double max_gap_s = 0.5;  // a longer gap in a track's rows restarts its history
};

struct LivePedestrian {
  int track_id = -1;
  features::FeatureValues values{};
  int crossing_state = 0;  // run-time estimate, the state input of with-state models
};

struct LiveEstimate {
  int track_id = -1;
  bool ready = false;
  std::vector<float> p_raw;       // per horizon, this frame's model output
  std::vector<float> p_smoothed;  // per horizon, after the EMA
  std::vector<uint8_t> crossing;  // per horizon, the hysteresis decision
};

class LiveIntent {
 public:
  static std::unique_ptr<LiveIntent> Create(const LiveIntentConfig& config);
  static std::unique_ptr<LiveIntent> FromRuntime(std::unique_ptr<IntentRuntime> runtime,
                                                 const LiveIntentConfig& config);

  // One call per frame, times increasing; out[i] for peds[i].
  void Process(int64_t t_us, const std::vector<LivePedestrian>& peds,
               std::vector<LiveEstimate>* out);
  void Forget(int track_id);

  const ModelInfo& info() const { return runtime_->info(); }
  const std::vector<double>& horizons_s() const { return runtime_->info().protocol.horizons_s; }
  double RowRateHz() const { return runtime_->info().RowRateHz(); }
  int ContextRows() const { return runtime_->info().context_rows; }

  // The window rows of one track at time t (exposed for tests); false when not covered.
  bool WindowRows(int track_id, int64_t t_us, std::vector<features::PcncRow>* rows) const;

 private:
  LiveIntent(std::unique_ptr<IntentRuntime> runtime, const LiveIntentConfig& config);
  struct Obs {
    int64_t t_us;
    features::FeatureValues v;
    int state;
  };
  struct Track {
    std::deque<Obs> obs;
    std::vector<float> p_s;
    std::vector<uint8_t> decision;
    int64_t last_t_us = 0;
    bool smoothed = false;
  };
  std::unique_ptr<IntentRuntime> runtime_;
  LiveIntentConfig config_;
  std::unordered_map<int, Track> tracks_;
  // Scratch, reused every frame.
  std::vector<std::vector<features::PcncRow>> windows_;
  std::vector<PedestrianHistory> histories_;
  std::vector<IntentionEstimate> estimates_;
};

}  // namespace p2cws::intent
