// Private to src/intent: the LibTorch networks behind IntentModel. Only the two LibTorch
// translation units (intent_model.cpp, trainer.cpp) include this.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "intent/intent_model.h"

namespace p2cws::intent {

// One network: [B, T, D] (normalised F_t) -> logits [B, H, 2].
class IntentNetImpl : public torch::nn::Module {
 public:
  IntentNetImpl(const ModelSpec& spec, int D, int T, int H);
  torch::Tensor forward(torch::Tensor x);

 private:
  ModelSpec spec_;
  int D_, T_, H_, d_model_ = 0;
  std::vector<torch::nn::Linear> hidden_;  // FFNN
  torch::nn::Dropout dropout_{nullptr};    // FFNN between layers, transformer after the PE
  torch::nn::GRU gru_{nullptr};
  torch::nn::TransformerEncoder encoder_{nullptr};
  torch::Tensor pe_;  // [T, d_model] sinusoidal table (buffer)
  std::vector<torch::nn::Linear> heads_;
};
TORCH_MODULE(IntentNet);

// AdamW (decoupled weight decay, Loshchilov & Hutter; the update of torch.optim.AdamW) and
// gradient-norm clipping over one flat buffer that every parameter of a module is a view of:
// ~10 tensor ops per step instead of ~10 per parameter tensor, which dominates at batch 4.
class FlatAdamW {
 public:
  FlatAdamW(torch::nn::Module& module, double lr, double weight_decay, double beta1 = 0.9,
            double beta2 = 0.999, double eps = 1e-8);
  void ZeroGrad() { grad_.zero_(); }
  // Scales the gradient so that its global L2 norm is at most max_norm (torch's
  // clip_grad_norm_: factor max_norm / (norm + 1e-6) when below 1). Returns the norm.
  double ClipGradNorm(double max_norm);
  void Step();
  void set_lr(double lr) { lr_ = lr; }

 private:
  torch::Tensor param_, grad_, m_, v_;
  double lr_, wd_, b1_, b2_, eps_;
  int64_t t_ = 0;
};

struct IntentModel::Impl {
  ModelInfo info;
  mutable std::vector<IntentNet> members;
  torch::Tensor mean, inv_std;  // [D], undefined when not standardising

  // Raw F_t [B, T, D] -> normalised.
  torch::Tensor Normalize(const torch::Tensor& x) const;
  // Raw F_t -> P(crossing) [B, H], members averaged, change heads turned into crossing.
  torch::Tensor Proba(const torch::Tensor& x_raw) const;
  void SetNormalization(const std::vector<float>& mean, const std::vector<float>& stddev);
};

}  // namespace p2cws::intent
