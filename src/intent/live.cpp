#include "intent/live.h"

#include <cmath>

#include "core/error.h"

namespace p2cws::intent {

namespace {
// Columns held from the last observation instead of interpolated (counts and categories).
bool Held(int col) { return col == features::kFeatNGroup || col == features::kFeatELoc; }
}  // namespace

std::unique_ptr<LiveIntent> LiveIntent::Create(const LiveIntentConfig& config) {
  return FromRuntime(IntentRuntime::Create({config.model_path, config.threads}), config);
}

std::unique_ptr<LiveIntent> LiveIntent::FromRuntime(std::unique_ptr<IntentRuntime> runtime,
                                                    const LiveIntentConfig& config) {
  const ModelInfo& info = runtime->info();
  if (!config.feature_mode.empty() && config.feature_mode != info.features.mode) {
    throw core::Error("intent model '" + config.model_path + "' was trained on `" +
                      info.features.mode + "` features, but the run asks for `" +
                      config.feature_mode +
                      "` (features.mode in the site file): retrain the "
                      "model on rows of that mode or change the mode");
  }
  if (!(info.RowRateHz() > 0))
    throw core::Error("intent model '" + config.model_path + "': row rate must be > 0");
  if (!(config.off_threshold <= config.on_threshold))
    throw core::Error("intent: off_threshold must be <= on_threshold");
  return std::unique_ptr<LiveIntent>(new LiveIntent(std::move(runtime), config));
}

LiveIntent::LiveIntent(std::unique_ptr<IntentRuntime> runtime, const LiveIntentConfig& config)
    : runtime_(std::move(runtime)), config_(config) {}

void LiveIntent::Forget(int track_id) { tracks_.erase(track_id); }

bool LiveIntent::WindowRows(int track_id, int64_t t_us,
                            std::vector<features::PcncRow>* rows) const {
  const auto it = tracks_.find(track_id);
  if (it == tracks_.end() || it->second.obs.empty()) return false;
  const auto& obs = it->second.obs;
  const int T = ContextRows();
  const double period_us = 1e6 / RowRateHz();
  const double t0 = static_cast<double>(t_us) - (T - 1) * period_us;
  // Half a row period of slack: a window starting a hair before the first observation (frame
  // timestamps rounded to microseconds) is still covered.
  if (static_cast<double>(obs.front().t_us) > t0 + 0.5 * period_us) return false;
  rows->resize(T);
  size_t j = 0;  // obs[j].t_us <= tau < obs[j+1].t_us
  for (int k = 0; k < T; ++k) {
    const double tau = t0 + k * period_us;
    while (j + 1 < obs.size() && static_cast<double>(obs[j + 1].t_us) <= tau) ++j;
    const Obs& a = obs[j];
    const Obs* b = j + 1 < obs.size() ? &obs[j + 1] : nullptr;
    double w = 0;  // weight of b
    if (b && tau > static_cast<double>(a.t_us))
      w = (tau - static_cast<double>(a.t_us)) / static_cast<double>(b->t_us - a.t_us);
    if (tau < static_cast<double>(a.t_us)) w = 0;  // inside the slack before the first row
    features::PcncRow& r = (*rows)[k];
    r.frame = static_cast<int64_t>(std::llround(tau * RowRateHz() / 1e6));  // informational
    for (int c = 0; c < features::kNumFeatureValues; ++c) {
      const double va = a.v[c];
      double v = va;
      if (b && w > 0 && !Held(c)) {
        const double vb = b->v[c];
        if (std::isfinite(va) && std::isfinite(vb))
          v = va + w * (vb - va);
        else if (!std::isfinite(va))
          v = w >= 0.5 ? vb : va;  // the nearer one
      }
      r.values[c] = static_cast<float>(v);
    }
    r.crossing = a.state;
  }
  return true;
}

void LiveIntent::Process(int64_t t_us, const std::vector<LivePedestrian>& peds,
                         std::vector<LiveEstimate>* out) {
  const int H = static_cast<int>(horizons_s().size());
  const int T = ContextRows();
  const int64_t keep_us = static_cast<int64_t>((T + 2) * 1e6 / RowRateHz()) + 1;
  const int64_t max_gap_us = static_cast<int64_t>(config_.max_gap_s * 1e6);
  out->resize(peds.size());
  windows_.resize(peds.size());
  histories_.assign(peds.size(), PedestrianHistory{});
  for (size_t i = 0; i < peds.size(); ++i) {
    Track& tr = tracks_[peds[i].track_id];
    if (!tr.obs.empty() && (t_us <= tr.obs.back().t_us || t_us - tr.obs.back().t_us > max_gap_us)) {
      tr.obs.clear();  // time went backwards or a long gap: the old rows are not this context
      tr.smoothed = false;
    }
    tr.obs.push_back({t_us, peds[i].values, peds[i].crossing_state});
    // Keep the observations the next window can need (one before its start).
    while (tr.obs.size() > 2 && t_us - tr.obs[1].t_us > keep_us) tr.obs.pop_front();
    histories_[i].track_id = peds[i].track_id;
    if (WindowRows(peds[i].track_id, t_us, &windows_[i])) {
      histories_[i].rows = windows_[i].data();
      histories_[i].count = T;
    }
  }
  runtime_->Process(histories_, &estimates_);
  for (size_t i = 0; i < peds.size(); ++i) {
    LiveEstimate& e = (*out)[i];
    Track& tr = tracks_[peds[i].track_id];
    e.track_id = peds[i].track_id;
    e.ready = estimates_[i].ready;
    if (!e.ready) {
      e.p_raw.clear();
      e.p_smoothed.clear();
      e.crossing.clear();
      continue;
    }
    e.p_raw = estimates_[i].p_crossing;
    if (!tr.smoothed) {
      tr.p_s = e.p_raw;
      tr.decision.assign(H, 0);
      for (int h = 0; h < H; ++h) tr.decision[h] = tr.p_s[h] >= config_.on_threshold;
      tr.smoothed = true;
    } else {
      const double dt_s = (t_us - tr.last_t_us) * 1e-6;
      const double a =
          config_.smoothing_tau_s > 0 ? 1.0 - std::exp(-dt_s / config_.smoothing_tau_s) : 1.0;
      for (int h = 0; h < H; ++h) {
        tr.p_s[h] += static_cast<float>(a * (e.p_raw[h] - tr.p_s[h]));
        if (tr.p_s[h] >= config_.on_threshold)
          tr.decision[h] = 1;
        else if (tr.p_s[h] <= config_.off_threshold)
          tr.decision[h] = 0;
      }
    }
    tr.last_t_us = t_us;
    e.p_smoothed = tr.p_s;
    e.crossing = tr.decision;
  }
}

}  // namespace p2cws::intent
