// SPATEM -> signal-group states with predicted phase ends: the plain input the warning engine's
// signal rules take (the lead wires it in; no dependency on src/warn).
//
// For each MovementState of each IntersectionState: the current phase is the first
// MovementEvent of state-time-speed (ISO TS 19091 / J2735: the list is "now", then later
// phases); its TimeChangeDetails minEndTime / maxEndTime / likelyTime are TimeMarks — tenths of
// a second within the UTC hour — turned into times on the caller's clock:
//   delta_s = ((mark - now_tenths_of_hour) wrapped into [-18000, 18000)) / 10
//   end_s   = t_s + delta_s
// so a mark just after the hour seen just before it (and vice versa) lands on the right side of
// the wrap; 36000 (leap second) is the end of the hour; 36001 (unknown) leaves the field empty.
// A negative delta means the earliest end is already past (the phase may end at any moment).
//
// State mapping (MovementPhaseState, ISO TS 19091 / SAE J2735 semantics), docs/V2X.md:
//   stop-Then-Proceed, stop-And-Remain, pre-Movement (red + amber)          -> "red"
//   permissive- / protected-Movement-Allowed                                 -> "green"
//   permissive- / protected-clearance, caution-Conflicting-Traffic (flashing) -> "amber"
//   unavailable, dark                                                        -> "unknown"
//
//   std::vector<SignalGroupState> s = PredictSignalPhases(DecodeSpatem(p, n).spat, now_utc_us,
//                                                         video_t_s);
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "v2x/mapem.h"

namespace p2cws::v2x {

struct SignalGroupState {
  int intersection_id = 0;
  int group = 0;                          // SignalGroupID
  std::string state;                      // red | amber | green | unknown
  std::string phase;                      // the MovementPhaseState identifier
  bool protected_movement = false;        // protected-Movement-Allowed / protected-clearance
  double t_s = 0;                         // when this state was observed, on the caller's clock
  std::optional<double> min_end_s;        // earliest end of the phase, same clock
  std::optional<double> max_end_s;        // latest end
  std::optional<double> likely_end_s;     // most likely end
  std::optional<std::string> next_state;  // the second MovementEvent's state, when sent
};

// The red / amber / green / unknown of a phase (table above).
const char* SignalStateOf(MovementPhaseState s);

// Seconds from `now_utc_us` to the TimeMark `mark` (wrapped to the nearest half hour); nullopt
// for 36001 (unknown) or a value outside 0..36000.
std::optional<double> SecondsUntilTimeMark(int mark, int64_t now_utc_us);

// One entry per MovementState (intersection order, then movement order). `now_utc_us` is the
// receiver's UTC clock (for the hour the TimeMarks refer to); `t_s` the same instant on the
// caller's clock (video time, or now_utc_us / 1e6).
std::vector<SignalGroupState> PredictSignalPhases(const Spat& spat, int64_t now_utc_us, double t_s);

}  // namespace p2cws::v2x
