#include "intent/crossval.h"

#include <algorithm>
#include <map>
#include <memory>
#include <set>

#include "core/error.h"

namespace p2cws::intent {

CrossValResult CrossValidate(const std::vector<features::PcncTrack>& tracks,
                             const std::vector<features::PcncTrack>* val, int folds,
                             const ModelSpec& spec, const features::FeatureConfig& features,
                             const WindowProtocol& protocol, const TrainConfig& config) {
  std::set<std::string> videos;
  for (const auto& t : tracks) videos.insert(t.video);
  if (folds < 2 || folds > static_cast<int>(videos.size()))
    throw core::Error("cross-validation: --folds must be in [2, " + std::to_string(videos.size()) +
                      "] (number of videos)");
  std::map<std::string, int> fold_of;
  int k = 0;
  for (const auto& v : videos) fold_of[v] = k++ % folds;

  std::unique_ptr<WindowSet> val_set;
  if (val)
    val_set = std::make_unique<WindowSet>(
        BuildWindowSet(*val, protocol, WindowStride::kReference, features));

  std::vector<WindowSet> held(folds);
  std::vector<std::vector<float>> probs(folds);
  for (int f = 0; f < folds; ++f) {
    std::vector<features::PcncTrack> tr, te;
    for (const auto& t : tracks) (fold_of[t.video] == f ? te : tr).push_back(t);
    const WindowSet train = BuildWindowSet(tr, protocol, config.stride, features);
    try {
      held[f] = BuildWindowSet(te, protocol, WindowStride::kReference, features);
    } catch (const core::Error&) {
      continue;  // a fold whose tracks are all too short holds no window
    }
    const IntentModel m = Train(train, val_set.get(), spec, features, protocol, config);
    probs[f] = Predict(m, held[f]);
  }
  CrossValResult r;
  std::vector<const WindowSet*> parts;
  for (int f = 0; f < folds; ++f) {
    if (held[f].size() == 0) continue;
    parts.push_back(&held[f]);
    r.probs.insert(r.probs.end(), probs[f].begin(), probs[f].end());
    r.fold.insert(r.fold.end(), held[f].size(), f);
  }
  r.windows = ConcatWindowSets(parts);
  r.pooled =
      Evaluate(r.windows, r.probs, std::vector<float>(protocol.horizons_s.size(), config.threshold),
               features.with_state);
  return r;
}

}  // namespace p2cws::intent
