#include "v2x/signal_phase.h"

namespace p2cws::v2x {

const char* SignalStateOf(MovementPhaseState s) {
  switch (s) {
    case MovementPhaseState::kStopThenProceed:
    case MovementPhaseState::kStopAndRemain:
    case MovementPhaseState::kPreMovement:
      return "red";
    case MovementPhaseState::kPermissiveMovementAllowed:
    case MovementPhaseState::kProtectedMovementAllowed:
      return "green";
    case MovementPhaseState::kPermissiveClearance:
    case MovementPhaseState::kProtectedClearance:
    case MovementPhaseState::kCautionConflictingTraffic:
      return "amber";
    case MovementPhaseState::kUnavailable:
    case MovementPhaseState::kDark:
      break;
  }
  return "unknown";
}

std::optional<double> SecondsUntilTimeMark(int mark, int64_t now_utc_us) {
  if (mark < 0 || mark > kTimeMarkLeapSecond) return std::nullopt;
  constexpr int64_t kHourUs = 3600LL * 1000000;
  int64_t in_hour_us = now_utc_us % kHourUs;
  if (in_hour_us < 0) in_hour_us += kHourUs;
  // Tenths of a second, as exact integers in microseconds: mark * 100000 us.
  int64_t delta_us = static_cast<int64_t>(mark) * 100000 - in_hour_us;
  if (delta_us >= kHourUs / 2) delta_us -= kHourUs;
  if (delta_us < -kHourUs / 2) delta_us += kHourUs;
  return static_cast<double>(delta_us) / 1e6;
}

std::vector<SignalGroupState> PredictSignalPhases(const Spat& spat, int64_t now_utc_us,
                                                  double t_s) {
  std::vector<SignalGroupState> out;
  for (const IntersectionState& is : spat.intersections) {
    for (const MovementState& m : is.states) {
      if (m.events.empty()) continue;  // SIZE(1..16): only a hand-built Spat can have none
      const MovementEvent& now = m.events.front();
      SignalGroupState s;
      s.intersection_id = is.id.id;
      s.group = m.signal_group;
      s.state = SignalStateOf(now.event_state);
      s.phase = MovementPhaseStateName(now.event_state);
      s.protected_movement = now.event_state == MovementPhaseState::kProtectedMovementAllowed ||
                             now.event_state == MovementPhaseState::kProtectedClearance;
      s.t_s = t_s;
      if (now.timing) {
        const auto at = [&](std::optional<int> mark) -> std::optional<double> {
          if (!mark) return std::nullopt;
          const std::optional<double> d = SecondsUntilTimeMark(*mark, now_utc_us);
          if (!d) return std::nullopt;
          return t_s + *d;
        };
        s.min_end_s = at(now.timing->min_end_time);
        s.max_end_s = at(now.timing->max_end_time);
        s.likely_end_s = at(now.timing->likely_time);
      }
      if (m.events.size() > 1) s.next_state = SignalStateOf(m.events[1].event_state);
      out.push_back(std::move(s));
    }
  }
  return out;
}

}  // namespace p2cws::v2x
