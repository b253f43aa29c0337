// Accuracy and F1 as the paper defines them (Section V: (TP+TN)/all, 2TP/(2TP+FP+FN), crossing =
// positive), and the two baselines every model is reported beside: copy-state (predict the last
// observed crossing state) and majority (the most frequent label of the evaluated windows, i.e.
// the best constant predictor in hindsight; ties -> not crossing). Torch-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "intent/dataset.h"

namespace p2cws::intent {

struct Confusion {
  int64_t tp = 0, tn = 0, fp = 0, fn = 0;
  void Add(int label, int pred) {
    if (label)
      (pred ? tp : fn)++;
    else
      (pred ? fp : tn)++;
  }
  int64_t Total() const { return tp + tn + fp + fn; }
  int64_t Correct() const { return tp + tn; }
  double Accuracy() const { return Total() ? double(Correct()) / Total() : 0.0; }
  double F1() const { return (2 * tp + fp + fn) ? 2.0 * tp / (2 * tp + fp + fn) : 0.0; }
  Confusion& operator+=(const Confusion& o) {
    tp += o.tp;
    tn += o.tn;
    fp += o.fp;
    fn += o.fn;
    return *this;
  }
};

struct HorizonMetrics {
  double horizon_s = 0;
  Confusion model;
  Confusion copy_state;
  Confusion majority;
  int majority_label = 0;
  Confusion transitions;  // the model on windows whose label != last observed state
  double nll = 0;         // mean negative log-likelihood of the model's probabilities
  int64_t windows() const { return model.Total(); }
  int64_t transition_windows() const { return transitions.Total(); }
  double transition_accuracy() const { return transitions.Accuracy(); }
};

// A model's decision. With the state input (flip_rule), a change of state is predicted iff
// P(label != last state) > threshold; without it, crossing iff P(crossing) > threshold. At 0.5
// both are the argmax; a with-state threshold above 0.5 makes the model flip only when sure.
inline int Decide(float p_cross, int last_state, float threshold, bool flip_rule) {
  if (!flip_rule) return p_cross > threshold ? 1 : 0;
  const float p_flip = last_state ? 1.f - p_cross : p_cross;
  return p_flip > threshold ? 1 - last_state : last_state;
}

// probs: set.size() * H probabilities of crossing; thresholds per horizon (0.5 if empty).
std::vector<HorizonMetrics> Evaluate(const WindowSet& set, const std::vector<float>& probs,
                                     const std::vector<float>& thresholds = {},
                                     bool flip_rule = false);

// "1.5" style key for a horizon (shortest decimal form).
std::string HorizonKey(double h);

}  // namespace p2cws::intent
