// DenmService — the DEN basic service of EN 302 637-3 for the warning engine's conflicts: one
// actionID per conflict, repeated every `repetition_interval_ms` with a short validity, updated
// as the conflict evolves, cancelled (termination = isCancellation) when it clears.
//
// Inputs per Tick: the UTC time `now_utc_us` and the engine's HazardEvents since the last tick.
// Output: the DENMs due now, each with the conflict it belongs to. Deterministic: the same
//   events at the same times give the same DENMs (a simulated clock drives the tests).
// Rules:
//   * kNew (or the first kUpdate of an unknown conflict) at level >= min_level: new actionID
//     (this station, next sequence number), detectionTime = event time, referenceTime = now,
//     sent at once, then every repetition interval. Below min_level it is remembered and
//     announced when an update reaches min_level.
//   * kUpdate: same actionID; detectionTime = event time, referenceTime = now (EN 302 637-3
//     "update"); sent at the next repetition slot, at once when the level rises.
//   * kCancel: a termination DENM (management container only) at once, repeated for
//     `termination_repetition_ms`, then the conflict is forgotten.
//   * A conflict with no event for validity_duration_s after its detectionTime has expired at
//     every receiver: it stops being repeated (counted as expired, no termination sent).
// Errors: the constructor throws core::Error for out-of-range configuration values.
//
//   DenmService denm(DenmServiceConfig{}, /*station_id=*/77, RsuGeo(ref));
//   for (const DenmOut& d : denm.Tick(now_us, events)) send(EncodeDenm(d.denm));
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "v2x/denm.h"
#include "v2x/inputs.h"

namespace p2cws::v2x {

struct DenmServiceConfig {
  int64_t repetition_interval_ms = 100;     // V2X.md: repeat every 100 ms on the same actionID
  int validity_duration_s = 2;              // 2-3 s for a pedestrian warning (default 600 s: far
                                            // too long for a moving pedestrian)
  int64_t termination_repetition_ms = 300;  // repeat the cancellation this long (lossy radio)
  HazardLevel min_level = HazardLevel::kWarning;  // advisories alone are not broadcast
  uint8_t cause_code = kCauseCollisionRisk;       // 97
  // collisionRisk sub-cause: vulnerableRoadUser (4) in the CDD V1.3.1 that DENM V1.3.1 uses
  // (collisionRiskWithPedestrian (5) only exists from CDD V2.2).
  uint8_t sub_cause_code = kSubCauseVulnerableRoadUser;
  int relevance_distance = 1;           // RelevanceDistance lessThan100m
  int relevance_traffic_direction = 0;  // allTrafficDirections
  uint16_t first_sequence_number = 0;
};

struct DenmOut {
  uint64_t conflict_id = 0;
  Denm denm;
};

struct DenmServiceStats {
  int64_t created = 0;  // new actionIDs
  int64_t updates = 0;
  int64_t terminations = 0;  // conflicts cancelled with a termination DENM
  int64_t expired = 0;       // stopped after validity without a cancel
  int64_t below_level = 0;   // events for conflicts not (yet) at min_level
  int64_t unknown_cancels = 0;
  int64_t invalid_events = 0;  // non-finite conflict position (ignored)
  int64_t generated = 0;       // DENMs returned by Tick
};

class DenmService {
 public:
  DenmService(const DenmServiceConfig& config, uint32_t station_id, const RsuGeo& geo);
  std::vector<DenmOut> Tick(int64_t now_utc_us, const std::vector<HazardEvent>& events);
  size_t active() const { return entries_.size(); }
  const DenmServiceStats& stats() const { return stats_; }

 private:
  struct Entry {
    bool announced = false;
    bool terminating = false;
    uint16_t sequence_number = 0;
    HazardEvent last;
    int64_t detection_its = 0;
    int64_t reference_its = 0;
    int64_t next_send_us = 0;
    int64_t terminate_until_us = 0;
  };
  void Apply(const HazardEvent& e, int64_t now_us, int64_t now_its);
  Denm Build(const Entry& e) const;

  DenmServiceConfig config_;
  uint32_t station_id_;
  RsuGeo geo_;
  uint16_t next_sequence_;
  std::map<uint64_t, Entry> entries_;
  DenmServiceStats stats_;
};

}  // namespace p2cws::v2x
