// Signal states for the warning engine: the names of the states and of the indicator, a scenario's
// or a site's signal plan, and the `p2cws run --signals FILE.jsonl` replay.
//
// Replay file: one JSON object per line, {"t_s": 12.0, "group": 1, "state": "red"} (t_s in
// video time, seconds; group 0..255, SAE J2735 SignalGroupID; state red | amber | green), times
// not decreasing. Blank lines and lines starting with '#' are skipped. The state of a group holds
// from its line's t_s until the group's next line.
//
//   warn::SignalPlan plan = warn::LoadSignalReplay("signals.jsonl");   // throws core::Error
//   tick.signals = plan.StatesAt(t_s);
//
// Errors: core::Error "FILE:LINE: what" (not JSON, a missing or unknown key, a wrong type, a
// group outside 0..255, an unknown state, a time that goes back, no line at all).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "warn/types.h"

namespace p2cws::warn {

// Where the warning stage's signal states come from: a plan (a scenario's `signals:`, the
// `run --signals` replay) or, in `serve`, the SPATEMs received (service/signal_input.h). Called
// once per frame from the pipeline thread; implementations must be thread-safe.
class SignalSource {
 public:
  virtual ~SignalSource() = default;
  // The state of every group known at t_s, on the source's clock (video time for a replay, UNIX
  // seconds live); next_change_us in microseconds on that clock. A group without a (fresh) state
  // is absent: the engine then applies no signal rule to it.
  virtual std::map<int, SignalInput> StatesAt(double t_s) const = 0;
};

// Per group, its states from each time on (seconds, increasing).
struct SignalPlan : SignalSource {
  std::map<int, std::vector<std::pair<double, SignalState>>> phases;
  // The state of every group at t_s (a group whose first phase starts after t_s is absent).
  std::map<int, SignalInput> StatesAt(double t_s) const override;
  std::vector<int> Groups() const;
};

SignalPlan LoadSignalReplay(const std::string& path);
// The same from text (`name` for messages).
SignalPlan ParseSignalReplay(const std::string& text, const std::string& name);

}  // namespace p2cws::warn
