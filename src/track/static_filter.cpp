#include "track/static_filter.h"

#include <cmath>
#include <iterator>

namespace p2cws::track {

bool StaticFilter::Update(int id, int64_t t_us, const core::BoxTlwhPx& box, bool pose_attempted,
                          bool pose_confident) {
  ++stats_.updates;
  auto it = tracks_.find(id);
  if (!config_.enabled || !box.Valid() || !(box.h > 0) ||
      (it != tracks_.end() && t_us < it->second.last_t_us)) {
    ++stats_.rejected;
    return it != tracks_.end() && it->second.is_static;
  }
  const double u = box.x + 0.5 * box.w, v = box.y + box.h;
  if (it == tracks_.end()) {
    State s;
    s.anchor_u = u;
    s.anchor_v = v;
    s.anchor_t_us = s.last_t_us = t_us;
    it = tracks_.emplace(id, s).first;
  }
  State& s = it->second;
  s.last_t_us = t_us;
  const double drift = std::hypot(u - s.anchor_u, v - s.anchor_v) / box.h;
  if (drift > config_.max_drift_box_h) {
    // It moved: a pedestrian again at once; the still period starts over from here.
    if (s.is_static) ++stats_.moved_again;
    s = State{};
    s.anchor_u = u;
    s.anchor_v = v;
    s.anchor_t_us = s.last_t_us = t_us;
    return false;
  }
  if (pose_attempted) ++s.pose_attempts;
  if (pose_confident) s.confident = true;
  const bool still_long = static_cast<double>(t_us - s.anchor_t_us) >= config_.min_still_s * 1e6;
  const bool now = !s.confident && still_long && s.pose_attempts >= config_.min_pose_attempts;
  if (now && !s.is_static) ++stats_.became_static;
  s.is_static = now;
  return now;
}

void StaticFilter::ForgetUnseenSince(int64_t t_us) {
  for (auto it = tracks_.begin(); it != tracks_.end();)
    it = it->second.last_t_us < t_us ? tracks_.erase(it) : std::next(it);
}

bool StaticFilter::IsStatic(int id) const {
  const auto it = tracks_.find(id);
  return it != tracks_.end() && it->second.is_static;
}

}  // namespace p2cws::track
