// Grouped k-fold cross-validation by video (torch-free header). PCNC val is 7 pedestrians of 3
// videos (70 windows at c = 0.5 s, h = 1.5 s, 3 of them transitions): too small to choose a
// model on. Folding the 50 training pedestrians by video (32 videos) gives every training
// window one out-of-fold prediction, never from a model that saw its video.
#pragma once

#include <string>
#include <vector>

#include "intent/metrics.h"
#include "intent/trainer.h"

namespace p2cws::intent {

struct CrossValResult {
  WindowSet windows;         // all held-out windows (reference stride), fold after fold
  std::vector<float> probs;  // out-of-fold P(crossing), windows.size() * H
  std::vector<int> fold;     // per window
  std::vector<HorizonMetrics> pooled;
};

// Folds: the distinct `video` values, sorted, dealt round-robin into `folds` groups. Training
// windows use config.stride; `val` (may be null) only serves early stopping.
CrossValResult CrossValidate(const std::vector<features::PcncTrack>& tracks,
                             const std::vector<features::PcncTrack>* val, int folds,
                             const ModelSpec& spec, const features::FeatureConfig& features,
                             const WindowProtocol& protocol, const TrainConfig& config);

}  // namespace p2cws::intent
