#include "intent/trainer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "core/error.h"
#include "intent/net_internal.h"
#include "intent/runtime.h"

namespace p2cws::intent {
namespace {

// Sets LibTorch's and OpenBLAS's thread counts for the training, restores them after.
class ThreadScope {
 public:
  explicit ThreadScope(int n) : old_(TorchThreads()) {
    if (n > 0) SetTorchThreads(n);
  }
  ~ThreadScope() { SetTorchThreads(old_); }

 private:
  int old_;
};

void CheckSet(const WindowSet& s, const ModelInfo& info, const char* what) {
  if (s.D != info.input_dim || s.T != info.context_rows ||
      s.H != static_cast<int>(info.protocol.horizons_s.size()))
    throw core::Error(std::string(what) + " windows are [T=" + std::to_string(s.T) +
                      ", D=" + std::to_string(s.D) + ", H=" + std::to_string(s.H) +
                      "], the model expects [T=" + std::to_string(info.context_rows) +
                      ", D=" + std::to_string(info.input_dim) +
                      ", H=" + std::to_string(info.protocol.horizons_s.size()) + "]");
  if (s.size() == 0) throw core::Error(std::string(what) + ": no windows");
}

torch::Tensor XTensor(const WindowSet& s) {
  return torch::from_blob(const_cast<float*>(s.x.data()), {s.size(), s.T, s.D}, torch::kFloat)
      .clone();
}

// Targets [N, H]: crossing, or "flips relative to the last state" for change heads.
torch::Tensor Targets(const WindowSet& s, bool change) {
  auto y = torch::empty({s.size(), s.H}, torch::kLong);
  auto a = y.accessor<int64_t, 2>();
  for (int w = 0; w < s.size(); ++w)
    for (int h = 0; h < s.H; ++h) a[w][h] = change ? s.IsTransition(w, h) : s.Label(w, h);
  return y;
}

struct ValScore {
  double accuracy = 0, loss = 0;
};

ValScore ScoreMember(IntentNet& net, const IntentModel::Impl& impl, const torch::Tensor& xv_norm,
                     const torch::Tensor& xv_raw, const WindowSet& val) {
  torch::NoGradGuard no_grad;
  net->eval();
  auto p = torch::softmax(net->forward(xv_norm), 2).select(2, 1);
  if (impl.info.predict_change) {
    auto s = xv_raw.select(1, val.T - 1).select(1, val.D - 1).unsqueeze(1);
    p = s * (1 - p) + (1 - s) * p;
  }
  auto y = torch::empty({val.size(), val.H}, torch::kFloat);
  auto a = y.accessor<float, 2>();
  for (int w = 0; w < val.size(); ++w)
    for (int h = 0; h < val.H; ++h) a[w][h] = static_cast<float>(val.Label(w, h));
  ValScore s;
  s.accuracy = ((p > 0.5).to(torch::kFloat) == y).to(torch::kFloat).mean().item<double>();
  auto pc = torch::clamp(y * p + (1 - y) * (1 - p), 1e-7, 1.0);
  s.loss = -torch::log(pc).mean().item<double>();
  return s;
}

}  // namespace

FlatAdamW::FlatAdamW(torch::nn::Module& module, double lr, double weight_decay, double beta1,
                     double beta2, double eps)
    : lr_(lr), wd_(weight_decay), b1_(beta1), b2_(beta2), eps_(eps) {
  torch::NoGradGuard no_grad;
  auto params = module.parameters();
  int64_t n = 0;
  for (const auto& p : params) n += p.numel();
  param_ = torch::empty({n});
  grad_ = torch::zeros({n});
  m_ = torch::zeros({n});
  v_ = torch::zeros({n});
  int64_t off = 0;
  for (auto& p : params) {
    const int64_t k = p.numel();
    auto view = param_.narrow(0, off, k).view(p.sizes());
    view.copy_(p);
    p.set_data(view);  // the module now trains the flat buffer
    p.mutable_grad() = grad_.narrow(0, off, k).view(p.sizes());  // accumulated in place
    off += k;
  }
}

double FlatAdamW::ClipGradNorm(double max_norm) {
  torch::NoGradGuard no_grad;
  const double norm = grad_.norm().item<double>();
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) grad_.mul_(coef);
  return norm;
}

void FlatAdamW::Step() {
  torch::NoGradGuard no_grad;
  ++t_;
  param_.mul_(1.0 - lr_ * wd_);
  m_.mul_(b1_).add_(grad_, 1.0 - b1_);
  v_.mul_(b2_).addcmul_(grad_, grad_, 1.0 - b2_);
  const double bc1 = 1.0 - std::pow(b1_, static_cast<double>(t_));
  const double bc2 = 1.0 - std::pow(b2_, static_cast<double>(t_));
  auto denom = (v_.sqrt() / std::sqrt(bc2)).add_(eps_);
  param_.addcdiv_(m_, denom, -lr_ / bc1);
}

const char* SelectByName(SelectBy s) {
  switch (s) {
    case SelectBy::kValAccuracy:
      return "val-accuracy";
    case SelectBy::kValLoss:
      return "val-loss";
    case SelectBy::kLastEpoch:
      return "last";
  }
  return "?";
}

SelectBy ParseSelectBy(const std::string& s) {
  if (s == "val-accuracy") return SelectBy::kValAccuracy;
  if (s == "val-loss") return SelectBy::kValLoss;
  if (s == "last") return SelectBy::kLastEpoch;
  throw core::Error("unknown selection '" + s + "' (expected val-accuracy, val-loss or last)");
}

std::string TrainConfigJson(const TrainConfig& c) {
  nlohmann::json j = {{"epochs", c.epochs},
                      {"batch_size", c.batch_size},
                      {"drop_last", c.drop_last},
                      {"lr", c.lr},
                      {"weight_decay", c.weight_decay},
                      {"lr_step_epochs", c.lr_step_epochs},
                      {"lr_gamma", c.lr_gamma},
                      {"clip_norm", c.clip_norm},
                      {"seed", c.seed},
                      {"stride", c.stride == WindowStride::kDense ? "dense" : "reference"},
                      {"select", SelectByName(c.select)},
                      {"standardize", c.standardize},
                      {"predict_change", c.predict_change},
                      {"transition_weight", c.transition_weight},
                      {"ensemble", c.ensemble},
                      {"threshold", c.threshold},
                      {"threads", c.threads}};
  return j.dump();
}

IntentModel Train(const WindowSet& train, const WindowSet* val, const ModelSpec& spec,
                  const features::FeatureConfig& features, const WindowProtocol& protocol,
                  const TrainConfig& cfg, TrainReport* report) {
  const auto t_start = std::chrono::steady_clock::now();
  if (cfg.epochs < 1) throw core::Error("train: epochs must be >= 1");
  if (cfg.batch_size < 1) throw core::Error("train: batch size must be >= 1");
  if (cfg.ensemble < 1) throw core::Error("train: ensemble must be >= 1");
  if (cfg.predict_change && !features.with_state)
    throw core::Error("train: change heads (--target change) need the state input");
  ThreadScope threads(cfg.threads);

  ModelInfo info;
  info.spec = spec;
  info.features = features;
  info.protocol = protocol;
  info.predict_change = cfg.predict_change;
  info.members = cfg.ensemble;
  if (!(cfg.threshold > 0.f && cfg.threshold < 1.f))
    throw core::Error("train: threshold must be in (0, 1)");
  info.thresholds.assign(protocol.horizons_s.size(), cfg.threshold);
  info.input_dim = features::FeatureDim(features);
  info.context_rows = protocol.ContextRows();
  CheckSet(train, info, "training");
  if (val) CheckSet(*val, info, "validation");
  const SelectBy select = val ? cfg.select : SelectBy::kLastEpoch;

  if (cfg.standardize) {
    // z-score over every context row of every training window; the state column stays 0/1.
    const int D = train.D;
    std::vector<double> sum(D, 0.0), sq(D, 0.0);
    const size_t rows = static_cast<size_t>(train.size()) * train.T;
    for (size_t r = 0; r < rows; ++r)
      for (int d = 0; d < D; ++d) {
        const double v = train.x[r * D + d];
        sum[d] += v;
        sq[d] += v * v;
      }
    info.feature_mean.resize(D);
    info.feature_std.resize(D);
    for (int d = 0; d < D; ++d) {
      const double m = sum[d] / rows, var = std::max(0.0, sq[d] / rows - m * m);
      const bool state_col = features.with_state && d == D - 1;
      info.feature_mean[d] = state_col ? 0.f : static_cast<float>(m);
      info.feature_std[d] = (state_col || var < 1e-12) ? 1.f : static_cast<float>(std::sqrt(var));
    }
  }
  nlohmann::json record = nlohmann::json::parse(TrainConfigJson(cfg));
  record["train_windows"] = train.size();
  record["val_windows"] = val ? val->size() : 0;

  IntentModel model = IntentModel::Create(info, cfg.seed);
  auto& impl = model.impl();
  const torch::Tensor x_raw = XTensor(train);
  const torch::Tensor x = impl.Normalize(x_raw).contiguous();
  const torch::Tensor y = Targets(train, cfg.predict_change);
  torch::Tensor weight = torch::ones({train.size(), train.H});
  if (cfg.transition_weight != 1.f) {
    auto a = weight.accessor<float, 2>();
    for (int w = 0; w < train.size(); ++w)
      for (int h = 0; h < train.H; ++h)
        if (train.IsTransition(w, h)) a[w][h] = cfg.transition_weight;
  }
  torch::Tensor xv_raw, xv;
  if (val) {
    xv_raw = XTensor(*val);
    xv = impl.Normalize(xv_raw).contiguous();
  }

  TrainReport local;
  TrainReport& rep = report ? *report : local;
  rep = TrainReport{};
  rep.train_windows = train.size();
  rep.val_windows = val ? val->size() : 0;
  const int N = train.size();
  std::vector<int64_t> order(N);
  for (int m = 0; m < cfg.ensemble; ++m) {
    IntentNet& net = impl.members[m];
    torch::manual_seed(cfg.seed + m);  // dropout masks
    std::mt19937_64 rng(cfg.seed * 1000003ULL + m);
    FlatAdamW opt(*net, cfg.lr, cfg.weight_decay);
    std::vector<torch::Tensor> best;
    double best_score = -1e300;
    int best_epoch = 0;
    rep.epochs.emplace_back();
    for (int epoch = 0; epoch < cfg.epochs; ++epoch) {
      // StepLR, stepped once per epoch.
      const double lr = cfg.lr * std::pow(cfg.lr_gamma, epoch / std::max(1, cfg.lr_step_epochs));
      opt.set_lr(lr);
      net->train();
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      double loss_sum = 0;
      int batches = 0;
      for (int b0 = 0; b0 < N; b0 += cfg.batch_size) {
        const int b = std::min(cfg.batch_size, N - b0);
        if (b < cfg.batch_size && cfg.drop_last && b0 > 0) break;
        auto idx = torch::from_blob(order.data() + b0, {b}, torch::kLong);
        auto xb = x.index_select(0, idx), yb = y.index_select(0, idx);
        auto wb = weight.index_select(0, idx);
        auto logits = net->forward(xb);  // [b, H, 2]
        auto nll = -torch::log_softmax(logits, 2).gather(2, yb.unsqueeze(2)).squeeze(2);  // [b, H]
        auto loss = (nll * wb).sum() / b;  // per-head mean over the batch, summed over heads
        opt.ZeroGrad();
        loss.backward();
        if (cfg.clip_norm > 0) opt.ClipGradNorm(cfg.clip_norm);
        opt.Step();
        loss_sum += loss.item<double>();
        ++batches;
      }
      EpochLog log;
      log.epoch = epoch;
      log.train_loss = batches ? loss_sum / batches : 0;
      double score = epoch;  // kLastEpoch: the latest is always best
      if (val) {
        const ValScore vs = ScoreMember(net, impl, xv, xv_raw, *val);
        log.val_accuracy = vs.accuracy;
        log.val_loss = vs.loss;
        if (select == SelectBy::kValAccuracy) score = vs.accuracy;
        if (select == SelectBy::kValLoss) score = -vs.loss;
      }
      rep.epochs.back().push_back(log);
      if (cfg.verbose)
        spdlog::info("member {} epoch {:2d}: train loss {:.4f}  val acc {:.4f}  val nll {:.4f}", m,
                     epoch, log.train_loss, log.val_accuracy, log.val_loss);
      // ">=": later epochs win ties, as the reference's `best_acc <= acc`.
      const bool better = select == SelectBy::kValLoss ? score > best_score : score >= best_score;
      if (better) {
        best_score = score;
        best_epoch = epoch;
        best.clear();
        for (const auto& p : net->parameters()) best.push_back(p.detach().clone());
      }
    }
    {
      torch::NoGradGuard no_grad;
      auto params = net->parameters();
      for (size_t i = 0; i < params.size(); ++i) params[i].copy_(best[i]);
    }
    net->eval();
    rep.best_epoch.push_back(best_epoch);
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  record["best_epoch"] = rep.best_epoch;
  record["seconds"] = rep.seconds;
  model.mutable_info().training_json = record.dump();
  return model;
}

std::vector<float> Predict(const IntentModel& model, const WindowSet& set) {
  const auto& info = model.info();
  if (set.D != info.input_dim || set.T != info.context_rows || set.H != model.NumHorizons())
    throw core::Error("predict: windows are [T=" + std::to_string(set.T) +
                      ", D=" + std::to_string(set.D) + ", H=" + std::to_string(set.H) +
                      "], the model expects [T=" + std::to_string(info.context_rows) +
                      ", D=" + std::to_string(info.input_dim) +
                      ", H=" + std::to_string(model.NumHorizons()) + "]");
  std::vector<float> out(static_cast<size_t>(set.size()) * set.H);
  constexpr int kChunk = 4096;
  for (int w0 = 0; w0 < set.size(); w0 += kChunk) {
    const int b = std::min(kChunk, set.size() - w0);
    model.PredictProba(set.Row(w0), b, out.data() + static_cast<size_t>(w0) * set.H);
  }
  return out;
}

}  // namespace p2cws::intent

namespace p2cws::intent::testing {

double FlatAdamWDeviationFromTorch(int steps, uint64_t seed) {
  ModelSpec spec;
  spec.arch = Arch::kGru;
  spec.layers = 2;
  spec.hidden = 16;
  const int D = 10, T = 5, H = 2, B = 8;
  torch::manual_seed(seed);
  IntentNet a(spec, D, T, H);
  IntentNet b(spec, D, T, H);
  {
    torch::NoGradGuard no_grad;
    auto pa = a->parameters(), pb = b->parameters();
    for (size_t i = 0; i < pa.size(); ++i) pb[i].copy_(pa[i]);
  }
  const double lr = 1e-2, wd = 1e-2, clip = 0.1;
  FlatAdamW fa(*a, lr, wd);
  torch::optim::AdamW ob(b->parameters(), torch::optim::AdamWOptions(lr).weight_decay(wd));
  for (int s = 0; s < steps; ++s) {
    auto x = torch::randn({B, T, D});
    auto y = torch::randint(0, 2, {B, H}, torch::kLong);
    auto loss_of = [&](IntentNet& net) {
      return -torch::log_softmax(net->forward(x), 2).gather(2, y.unsqueeze(2)).sum() / B;
    };
    fa.ZeroGrad();
    loss_of(a).backward();
    fa.ClipGradNorm(clip);
    fa.Step();
    ob.zero_grad();
    loss_of(b).backward();
    torch::nn::utils::clip_grad_norm_(b->parameters(), clip);
    ob.step();
  }
  double dev = 0;
  auto pa = a->parameters(), pb = b->parameters();
  for (size_t i = 0; i < pa.size(); ++i)
    dev = std::max(dev, (pa[i] - pb[i]).abs().max().item<double>());
  return dev;
}

}  // namespace p2cws::intent::testing
